# The robosuite / robomimic / LIBERO execution convention on rigid fingers: the gripper command only
# sets a direction (close above gripper_threshold, else open) and the fingers move at their speed limit.
defaults:
  - compliant
  - _self_

gripper: binary   # thresholded command, fingers at gripper_speed per step, stopping at the block
