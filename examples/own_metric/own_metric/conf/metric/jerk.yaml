# Minus the mean squared jerk of the end effector (an example metric from outside the study).
#   python -m study.run -m metric=jerk +experiment=paper hydra.searchpath=[pkg://own_metric.conf]
_target_: own_metric.jerk.Jerk
name: jerk                          # the job folder's name: runs/<scale>/<regime>/jerk/seed=<seed>
rate_hz: ${reciprocal:${sim.dt}}    # finite differences at the control rate of the recorded demos
ee_columns: [0, 1, 2]               # end-effector position columns of the state vector
