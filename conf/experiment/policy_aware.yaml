# @package _global_
# The policy-aware metrics (docs/decisions.md) under the paper's protocol: 2 regimes x (4 metrics + oracle + none)
# x seeds 42,0,7 = 36 jobs. Run into the paper grid's outputs and their rows join its results table
# (oracle and none are then found finished and skipped); conf/experiment/paper.yaml is unchanged.
#   python -m study.run -m +experiment=policy_aware [seed='range(0,20)']
defaults:
  - override /hydra/launcher: batched   # stacks of policies that share a learner: conf/hydra/launcher/batched.yaml

hydra:
  sweeper:
    params:
      regime: subtle,structural
      metric: ${metrics:policy_aware_conditions}   # the registry's list (study/metrics/__init__.py: SWEEP_LISTS)
      seed: 42,0,7
