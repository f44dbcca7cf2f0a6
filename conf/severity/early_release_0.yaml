# @package _global_
# Severity level 0 of early_release: defects.release_x = -0.02.
# Range: x where the gripper opens along the carry (m): from just past the pick-up side to inside the 5 cm goal disc (x >= 0.10).
defaults:
  - override /regime: early_release
defects:
  release_x: -0.02
