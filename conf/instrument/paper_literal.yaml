# @package _global_
# The paper-literal learner (one observation -> one action) on the compliant gripper: kept beside the
# default instrument because its seed spread is what the instrument screen answers (docs/decisions.md,
# the instrument). Its jobs live in `policy=mlp,sim=default/`.
defaults:
  - override /sim: default
  - override /policy: mlp
