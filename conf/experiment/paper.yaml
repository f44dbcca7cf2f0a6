# @package _global_
# The paper's grid: 2 regimes x 9 conditions x 3 seeds = 54 jobs.
#   python -m study.run -m +experiment=paper [seed='range(0,20)']
# The batched launcher trains the 9 conditions of each (regime, seed) as one stack of
# policies, two stacks at a time (conf/hydra/launcher/batched.yaml); the numbers are
# those of any other launcher (`hydra/launcher=joblib` gives the same folders and results).
defaults:
  - override /hydra/launcher: batched

hydra:
  sweeper:
    params:
      regime: subtle,structural
      metric: ${metrics:paper_conditions}   # the registry's list (study/metrics/__init__.py: SWEEP_LISTS)
      seed: 42,0,7
