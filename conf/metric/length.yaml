# Number of recorded steps: a demo cut short scores lower.
_target_: study.metrics.length.Length
name: length   # no parameters: the score is T itself
