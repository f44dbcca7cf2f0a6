# @package _global_
# Not a reading of the seed paper: the protocol of its author's follow-up (arXiv 2606.10229, its code
# github.com/aaravbedi/structural-defect-curation, _worker.py), where kNN, the isolation forest and
# trajectory alignment are fitted on a separate set of clean demos, not on the pool they score. That set
# is chosen by its labels: the one exception to the label wall (docs/decisions.md, episode length),
# used by +experiment=followup only. Every other option is ours. Never fitted.
reading:
  name: followup
  fitted: false
  metrics:
    knn: {fit_on: clean_set}
    iforest: {fit_on: clean_set}
    alignment: {fit_on: clean_set}
