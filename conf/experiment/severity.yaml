# @package _global_
# Detection under each injector at five severities: 5 injectors x 5 levels x 7 metrics x 10 seeds.
# Detection needs no policy, so every job stops after scoring (stage=detect): minutes, not hours.
#   python -m study.run -m +experiment=severity
defaults:
  - override /hydra/launcher: joblib   # detect jobs train nothing: nothing to stack

stage: detect

hydra:
  sweeper:
    params:
      +severity: glob(*)
      metric: smoothness,entropy,length,iforest,ensemble,knn,alignment
      seed: range(0,10)
