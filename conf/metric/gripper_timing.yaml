# When a demo first lets go after it grasped, over its length (the follow-up's structural-aware score,
# haptal-curate's gripper_timing): a block dropped in the carry reopens the gripper early.
_target_: study.metrics.gripper_timing.GripperTiming
name: gripper_timing
signal: state           # the measured finger closure (what a robot log records); action: the command
state_column: ${oc.select:testbed.gripper.state_column,6}     # the testbed's closure column (an audit: NumPy's 6 unless set)
action_column: ${oc.select:testbed.gripper.action_column,6}   # the testbed's finger command column
action_open: ${oc.select:testbed.gripper.action_open,0.0}     # the command value that opens (Fetch: +1)
action_closed: ${oc.select:testbed.gripper.action_closed,1.0} # and the one that closes (Fetch: -1)
open_threshold: 0.25    # below a quarter closed counts as open: a held block stops the fingers at 0.75 (NumPy) or 0.52 (Fetch)
