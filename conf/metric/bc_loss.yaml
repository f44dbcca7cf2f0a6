# Minus the held-out per-step action error of a small BC model cross-fitted over k folds of demos.
defaults:
  - training: default   # metric.training: the learned metrics' one training block (conf/metric/training/)
  - _self_

_target_: study.metrics.bc_loss.BCLoss
name: bc_loss
folds: 5           # each model trains on 80% of the demos: close to the whole pool, still held out
seed: ${seed}      # folds, initialisation and minibatches follow the job seed
