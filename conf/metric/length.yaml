# Number of recorded steps: a demo cut short scores lower.
_target_: study.metrics.length.Length
name: length
# Unset options take the class defaults (study/metrics/length.py); a reading sets them (conf/reading/):
#   kind: steps           the score is T, the number of recorded steps; action_path: minus the path
#                         length in action space (the seed paper's code), a more direct demo scores higher
#   action_columns: null  the action columns the path is measured over (kind=action_path); null: all
