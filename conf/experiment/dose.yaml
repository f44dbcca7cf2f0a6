# @package _global_
# Dose-response: each injector alone and the subtle mix at six contamination rates, under no
# curation and the oracle: 6 regimes x 6 rates x 2 conditions x 10 seeds = 720 jobs, success read
# on the large evaluation set. The structural regime is early_release alone, so its curve is
# early_release's (the same pools: a pool does not depend on the regime's name).
# The contamination-0 anchor is one pool for every curve, so it is swept once (`make dose` runs both):
#   python -m study.run -m +experiment=dose
#   python -m study.run -m +experiment=dose regime=clean regime.contamination=0
defaults:
  - override /hydra/launcher: batched   # stacks of policies that share a learner: conf/hydra/launcher/batched.yaml

hydra:
  sweeper:
    params:
      seed: range(0,10)
      regime.contamination: 0.05,0.1,0.2,0.3,0.4,0.6
      regime: action_noise,tremor,truncation,detour,early_release,subtle
      metric: none,oracle
