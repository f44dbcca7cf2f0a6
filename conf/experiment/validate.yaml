# @package _global_
# The instrument check (`make validate`, python -m study.validate): each gripper model x learner option,
# clean and each injector alone on 40% of the pool, trained on N demos of the whole pool (no curation),
# 10 seeds. `python -m study.validate` runs a part of it (its options pick sims, policies, conditions and
# seeds) under <outputs>/validate/ and tabulates it; its tables are read by page 02 (docs/decisions.md).
defaults:
  - override /hydra/launcher: batched   # stacks of policies that share a learner
  - override /rerun: "off"              # the check reads success rates only

hydra:
  sweeper:
    params:
      sim: compliant,rigid,binary
      policy: mlp,chunk
      regime: clean,action_noise,tremor,truncation,detour,early_release
      metric: none
      seed: range(0,10)
