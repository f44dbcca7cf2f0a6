# Mean of the rank-normalised per-demo signal metrics; inherits entropy's sign.
_target_: study.metrics.ensemble.Ensemble
name: ensemble
members: [smoothness, entropy, length, iforest]   # the metrics judging a demo's own motion, equal weight
rate_hz: ${reciprocal:${oc.select:testbed.dt,${sim.dt}}}   # passed to smoothness: sample rate of the demos
seed: ${seed}                                     # passed to iforest: follows the job seed
combine: rank_mean                                # ranks make each member count equally whatever its units
weights: null                                     # equal weights; any registered metric may be a member
gripper_columns:                                  # passed to a gripper_timing member: the testbed's finger columns
  state_column: ${oc.select:testbed.gripper.state_column,6}
  action_column: ${oc.select:testbed.gripper.action_column,6}
  action_open: ${oc.select:testbed.gripper.action_open,0.0}
  action_closed: ${oc.select:testbed.gripper.action_closed,1.0}
