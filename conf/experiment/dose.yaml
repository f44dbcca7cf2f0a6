# @package _global_
# Dose-response: each injector alone and the subtle mix at six contamination rates without curation,
# 6 regimes x 6 rates x 10 seeds = 360 jobs, success read on the large evaluation set. The structural
# regime is early_release alone, so its curve is early_release's (the same pools: a pool does not
# depend on the regime's name). `make dose` runs the three parts:
#   python -m study.run -m +experiment=dose regime=clean regime.contamination=0 metric=none,oracle
#   python -m study.run -m +experiment=dose
#   python -m study.run -m +experiment=dose regime=any_defect metric=oracle
# The contamination-0 anchor is one pool for every curve (20 jobs), and the oracle's curve is one per
# rate (60 jobs): its training sets, a pool's clean demos, are the same whichever injector spoils the
# rest (conf/regime/any_defect.yaml). 440 jobs in all.
defaults:
  - override /hydra/launcher: batched   # stacks of policies that share a learner: conf/hydra/launcher/batched.yaml

hydra:
  sweeper:
    params:
      seed: range(0,10)
      regime.contamination: 0.05,0.1,0.2,0.3,0.4,0.6
      regime: action_noise,tremor,truncation,detour,early_release,subtle
      metric: none
