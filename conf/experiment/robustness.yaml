# @package _global_
# The claims map: the paper grid at 10 seeds under each instrument variant kept by the screen (docs/decisions.md),
# 2 instruments x 2 regimes x 9 conditions x 10 seeds = 360 jobs. Seeds vary slowest, so an
# interrupted sweep holds whole seeds; `make robustness` resumes it.
#   python -m study.run -m +experiment=robustness [seed='range(0,20)']
defaults:
  - override /hydra/launcher: batched   # stacks of policies that share a learner: conf/hydra/launcher/batched.yaml

hydra:
  sweeper:
    params:
      seed: range(0,10)
      +instrument: default,paper_literal
      regime: subtle,structural
      metric: ${metrics:paper_conditions}   # the registry's list (study/metrics/__init__.py: SWEEP_LISTS)
