# Minus the mean squared jerk of the end effector (an example metric from outside the study).
#   python -m study.run -m metric=jerk +experiment=paper hydra.searchpath=[pkg://own_metric.conf]
_target_: own_metric.jerk.Jerk
name: jerk                          # the job folder's name: runs/<scale>/<regime>/jerk/seed=<seed>
# The demos' control rate is the testbed's (Fetch steps at 25 Hz, not the NumPy simulator's 20);
# an audit has no testbed and reads its dataset's frame period from sim.dt.
rate_hz: ${reciprocal:${oc.select:testbed.dt,${sim.dt}}}   # finite differences at that rate
ee_columns: [0, 1, 2]               # end-effector position columns of the state vector
