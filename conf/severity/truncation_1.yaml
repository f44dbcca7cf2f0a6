# @package _global_
# Severity level 1 of truncation: defects.truncation_keep = [0.4, 0.5].
# Range: fraction of the episode kept: from cut before the grasp ends to cut just before the place.
defaults:
  - override /regime: truncation
defects:
  truncation_keep: [0.4, 0.5]
