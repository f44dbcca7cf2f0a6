# A toy testbed registered from tests/seams/toy_testbed.py: the seam's test (tests/test_seams.py).
_target_: tests.seams.toy_testbed.ToyTestbed
name: toy
dt: ${sim.dt}
options:
  horizon: 60
gripper:
  state_column: 6
  action_column: 6
  action_open: 0.0
  action_closed: 1.0
