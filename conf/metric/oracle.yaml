# Keeps exactly the clean demos from the label table; handled by the runner, not a metric.
_target_: null
name: oracle
