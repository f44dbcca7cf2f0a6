# @package _global_
# Detection under each injector at five severities: 5 injectors x 5 levels x 7 metrics x 10 seeds.
# Detection needs no policy, so every job stops after scoring (stage=detect): minutes, not hours.
#   python -m study.run -m +experiment=severity
defaults:
  - override /hydra/launcher: batched   # one pool's detect jobs in one process: its pool loaded once

stage: detect

hydra:
  sweeper:
    params:
      +severity: glob(*)
      metric: ${metrics:paper_detectors}   # the registry's list (study/metrics/__init__.py: SWEEP_LISTS)
      seed: range(0,10)
