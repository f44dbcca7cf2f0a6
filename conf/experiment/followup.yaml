# @package _global_
# The follow-up study's protocol (arXiv 2606.10229; its code's pool and sizes): a pool of 80, 20 clean
# and 60 early releases, demos ending on success, every metric scoring the first steps of the
# shortest successful demo, kNN / isolation forest / alignment fitted on 50 clean demos drawn apart
# (reading=followup), keep the top 60 and train on them. `make followup` runs it on NumPy (10 seeds)
# and Fetch (5), with the timing ensemble and the instrument's check at N = 60:
#   python -m study.run -m +experiment=followup
defaults:
  - override /regime: early_release
  - override /reading: followup
  - override /hydra/launcher: batched   # stacks of policies that share a learner

regime:
  contamination: 0.75   # 60 of 80 defective: the follow-up's 20 clean and 60 early releases
scale:
  pool_size: 80
  n_train: 60           # train on the kept 60
curation:
  keep_fraction: 0.75   # keep the top 60 of 80
testbed:
  episode_end: success
detection:
  length_control: truncate
  truncate_t: auto      # the shortest demo that passed its success test (the follow-up's TRUNC_T)

hydra:
  sweeper:
    params:
      metric: ${metrics:followup_conditions}   # the registry's list (study/metrics/__init__.py: SWEEP_LISTS)
      seed: range(0,10)
