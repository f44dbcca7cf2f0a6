# The NumPy pick-and-place proxy (study/sim/), the study's first testbed and its default.
# Its physics are the `sim` group's (conf/sim/); nothing here changes a number.
name: numpy   # study/testbed/numpy_sim.py
dt: ${sim.dt}  # its control period is the simulator's
