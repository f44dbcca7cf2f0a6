# @package _global_
# The paper's grid: 2 regimes x 9 conditions x 3 seeds = 54 jobs.
#   python -m study.run -m +experiment=paper [seed='range(0,20)']
defaults:
  - override /hydra/launcher: joblib

hydra:
  sweeper:
    params:
      regime: subtle,structural
      metric: smoothness,entropy,length,iforest,ensemble,knn,alignment,oracle,none
      seed: 42,0,7
