# @package _global_
# Severity level 3 of action_noise: defects.noise_sigma_translation = 0.004.
# Range: AR(1) velocity-noise sd per step (m): 1 to 16 cm/s, from barely visible to a very shaky hand.
defaults:
  - override /regime: action_noise
defects:
  noise_sigma_translation: 0.004
