# @package _global_
# Severity level 4 of detour: defects.detour_steps = 12.
# Range: steps replayed backwards (0.1 to 0.6 s of motion at 20 Hz).
defaults:
  - override /regime: detour
defects:
  detour_steps: 12
