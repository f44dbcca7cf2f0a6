# @package _global_
# The paper's protocol sizes.
scale:
  name: paper
  pool_size: 400    # at 40% contamination the kept pool (240) always holds N=150
  n_train: 150      # every condition trains on exactly N=150 demos (the paper)
  n_rollouts: 50    # 50 fresh evaluation episodes (the paper): the headline success_rate
  n_eval: 500       # the large evaluation (success_rate_large): binomial sd <= 2.3 points, below the seeds' spread
