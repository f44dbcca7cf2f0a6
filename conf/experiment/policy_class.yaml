# @package _global_
# Policy classes: the default behaviour-cloning learner and the generative policy=diffusion without
# curation, on early release alone (the structural regime's defect) and on action noise at three
# contamination rates: 2 classes x 2 regimes x 3 rates x 10 seeds = 120 jobs; with the clean anchor
# (20 jobs) and the paper grid under policy=diffusion (180 jobs, its claims-map column). The default
# learner's jobs are the dose sweep's own (the same folders: `make dose` and this share them).
# `make policy-class` runs the three parts:
#   python -m study.run -m +experiment=policy_class regime=clean regime.contamination=0
#   python -m study.run -m +experiment=policy_class
#   python -m study.run -m +experiment=paper 'seed=range(0,10)' policy=diffusion
defaults:
  - override /hydra/launcher: batched   # stacks of policies that share a learner: conf/hydra/launcher/batched.yaml

hydra:
  sweeper:
    params:
      seed: range(0,10)
      policy: chunk,diffusion   # the default learner (docs/decisions.md, the instrument) and the generative one
      regime.contamination: 0.2,0.4,0.6   # the paper's 40% and one rate either side (docs/decisions.md, the policy-class study)
      regime: early_release,action_noise
      metric: none
