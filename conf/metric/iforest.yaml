# Isolation forest (Liu et al. 2008) on action summary features, fitted on the pool itself.
_target_: study.metrics.iforest.IForest
name: iforest
n_estimators: 200   # twice sklearn's 100: halves the score variance across seeds at little cost
seed: ${seed}       # tree randomness follows the job seed, so reruns are bit-identical
fit_on: pool   # fitted on the pool it scores (labels never read); clean_set: on clean demos, the follow-up protocol only
