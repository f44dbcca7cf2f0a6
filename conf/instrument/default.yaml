# @package _global_
# The study's instrument as conf/config.yaml composes it (rigid gripper, chunked learner; docs/decisions.md).
# Selecting it changes nothing: its jobs are the default jobs, in the default folders.
