# @package _global_
# Our reading of every choice the paper leaves open: each metric's, injector's and simulator's own
# defaults, as written (with a reason each) in conf/metric/, conf/defects/ and conf/sim/. Never fitted.
reading:
  name: ours
  fitted: false
