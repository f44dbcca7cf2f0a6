# @package _global_
# The claims map under each reading of the paper's open choices (conf/reading/): the paper grid at
# 10 seeds under ours (the default jobs: `make paper` runs them), author_code and paper_fit (fitted by
# `python -m study.fit` on the detection tables only; its downstream claims are predictions).
# 3 readings x 2 regimes x 9 conditions x 10 seeds = 540 jobs, 180 of them the default grid's. A reading
# that leaves a condition and the pool as an earlier reading has them makes that reading's job again:
# `make readings` runs each such job once (400 jobs; `python -m study.fit.shared` prints its sweeps),
# and the claims map counts it for both.
defaults:
  - override /hydra/launcher: batched   # stacks of policies that share a learner: conf/hydra/launcher/batched.yaml

hydra:
  sweeper:
    params:
      seed: range(0,10)
      reading: ours,author_code,paper_fit
      regime: subtle,structural
      metric: ${metrics:paper_conditions}   # the registry's list (study/metrics/__init__.py: SWEEP_LISTS)
