# @package _global_
# The paper grid on MuJoCo's Fetch pick-and-place (conf/testbed/fetch.yaml) at 10 seeds:
# 2 regimes x 9 conditions x 10 seeds = 180 jobs, and the instrument's clean-pool check (10 jobs).
# `make fetch` runs both parts:
#   python -m study.run -m +experiment=fetch regime=clean metric=none
#   python -m study.run -m +experiment=fetch
defaults:
  - override /testbed: fetch
  - override /hydra/launcher: batched   # stacks of policies that share a learner: conf/hydra/launcher/batched.yaml

scale:
  n_eval: 50   # the protocol's 50 episodes are the large set too: on Fetch, evaluation and the pools,
               #   not training, set the grid's cost (docs/decisions.md, the Fetch testbed)

hydra:
  sweeper:
    params:
      seed: range(0,10)
      regime: subtle,structural
      metric: ${metrics:paper_conditions}   # the registry's list (study/metrics/__init__.py: SWEEP_LISTS)
