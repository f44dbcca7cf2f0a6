# Write recording.rrd into the job folder.
mode: save
max_demos: 400     # every demo of a paper-scale pool
max_rollouts: 50   # every evaluation rollout
