# @package _global_
# The paper-literal learner (one observation -> one action) on the compliant gripper the study used
# before the instrument screen (docs/decisions.md): the instrument whose seed spread motivated it. Its jobs live in `sim=compliant,policy=mlp/`.
defaults:
  - override /sim: compliant
  - override /policy: mlp
