# Action spread: mean over action dimensions of the std over time (more spread scores higher).
_target_: study.metrics.entropy.Entropy
name: entropy
# Unset options take the class defaults (study/metrics/entropy.py); a reading sets them (conf/reading/):
#   action_columns: null  every action column; a subset, e.g. [0, 1, 2] leaves out the 0/1 gripper
#                         command, whose std (~0.5) dwarfs the translation deltas (<= 0.02)
#   sign: 1               +1: more spread scores higher (spread as diversity); -1: spread as
#                         inconsistency, the seed paper's code
#   normalise: false      true: each column's std over its pool mean, so every column counts equally
