# No curation: trains on the whole pool; handled by the runner, not a metric.
_target_: null
name: none
