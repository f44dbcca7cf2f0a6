# @package _global_
# Severity level 3 of tremor: defects.tremor_amplitude = 0.01.
# Range: tremor amplitude per step (m): 2.5 to 40 cm/s peak velocity, from physiological to pathological.
defaults:
  - override /regime: tremor
defects:
  tremor_amplitude: 0.01
