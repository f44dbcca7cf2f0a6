# @package _global_
# Tiny sizes for tests and CI: the same code, seconds per job.
scale:
  name: smoke
  pool_size: 40
  n_train: 12
  n_rollouts: 6
  n_eval: 20
policy:
  steps: 60
  hidden: 64        # a quarter of the paper's width: the smoke sweep's training CPU falls ~10x (same code)
  batch_size: 128
rerun:
  max_demos: 40
  max_rollouts: 6
