# The NumPy pick-and-place proxy (study/sim/), the study's first testbed and its default.
# Its physics are the `sim` group's (conf/sim/); nothing here changes a number.
_target_: study.testbed.numpy_sim.NumpyTestbed  # the registered class (study/testbed/registry.py)
name: numpy
dt: ${sim.dt}  # its control period is the simulator's
episode_end: horizon  # every demo runs the 100-step horizon, as the paper's; success: stops end_margin steps after placing
end_margin: 5         # with episode_end=success: 0.25 s recorded after the block rests in the goal
gripper:        # where its demos record the fingers (checked against the testbed's layout)
  state_column: 6   # the finger closure, 0 open .. 1 closed
  action_column: 6  # the commanded closure
  action_open: 0.0
  action_closed: 1.0
