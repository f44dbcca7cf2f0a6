# @package _global_
# Severity level 3 of truncation: defects.truncation_keep = [0.7, 0.8].
# Range: fraction of the episode kept: from cut before the grasp ends to cut just before the place.
defaults:
  - override /regime: truncation
defects:
  truncation_keep: [0.7, 0.8]
