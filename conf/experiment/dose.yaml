# @package _global_
# Dose-response: each injector alone and each paper regime's mix at six contamination rates, under
# no curation and the oracle: 7 regimes x 6 rates x 2 conditions x 10 seeds = 840 jobs. Success is
# read on the large evaluation set. Its contamination-0 anchor is one pool for every curve, so it is
# swept once, not per regime (`make dose` runs both):
#   python -m study.run -m +experiment=dose
#   python -m study.run -m +experiment=dose regime=clean regime.contamination=0
defaults:
  - override /hydra/launcher: joblib

hydra:
  sweeper:
    params:
      seed: range(0,10)
      regime.contamination: 0.05,0.1,0.2,0.3,0.4,0.6
      regime: action_noise,tremor,truncation,detour,early_release,subtle,structural
      metric: none,oracle
