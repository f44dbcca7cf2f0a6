# @package _global_
# The paper-literal learner (one observation -> one action) on the compliant gripper: kept beside the
# default instrument because its seed spread is what the instrument screen answers (docs/decisions.md,
# the instrument). Its jobs live in `sim=compliant,policy=mlp/`.
defaults:
  - override /sim: compliant
  - override /policy: mlp
