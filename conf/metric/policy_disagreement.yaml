# Mean per-step compatibility (Gandhi et al. 2023) with a bootstrap ensemble of small BC models.
defaults:
  - training: default   # metric.training: as bc_loss's, over each member's bootstrap resample
  - _self_

_target_: study.metrics.policy_disagreement.PolicyDisagreement
name: policy_disagreement
members: 5              # a small ensemble, as deep-ensemble practice: enough for a spread, one batched loop
novelty_quantile: 0.9   # the 10% of steps with the widest spread count as novel (DemInf's eta is in its own units)
loss_tolerance: 4.0     # DemInf's lambda, in the same z-scored action units: an error of 4 is fully incompatible
seed: ${seed}           # bootstrap draws, initialisation and minibatches follow the job seed
