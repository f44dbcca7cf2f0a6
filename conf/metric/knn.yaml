# Minus the mean distance to the k nearest demos in standardised state-trajectory + action features.
_target_: study.metrics.knn.KNN
name: knn
k: 5          # a few neighbours: robust to one near-duplicate, still local in a 400-demo pool
n_points: 10  # state path sampled at 10 normalised times: the task's phases, not its per-step noise
max_reference: 10000   # exact search up to 10^4 demos; larger pools search a random 10^4 subset (O(n m))
seed: ${seed}          # which subset, for pools above max_reference; follows the job seed
fit_on: pool   # fitted on the pool it scores (labels never read); clean_set: on clean demos, the follow-up protocol only
