# @package _global_
# Episode length as a confound (arXiv 2606.10229): demos recorded until just after success, so a block
# dropped in the carry runs to the horizon while a clean demo stops early. Detection only: the paper's
# seven and gripper timing on early release, 10 seeds; `make length` runs it whole and truncated
# (every metric sees the first steps of the shortest successful demo), on NumPy and on Fetch (5 seeds):
#   python -m study.run -m +experiment=length
#   python -m study.run -m +experiment=length detection.length_control=truncate detection.truncate_t=auto
defaults:
  - override /regime: structural
  - override /hydra/launcher: batched   # one pool's detect jobs in one process: its pool built once

stage: detect
testbed:
  episode_end: success   # recorded until end_margin steps after the success test first passes

hydra:
  sweeper:
    params:
      metric: ${metrics:length_detectors}   # the registry's list (study/metrics/__init__.py: SWEEP_LISTS)
      seed: range(0,10)
