# Minus the mean distance of the standardised state trajectory to the pool's mean trajectory.
_target_: study.metrics.alignment.Alignment
name: alignment
n_points: 50  # half the 100-step horizon: keeps the timing of each phase, resamples any length
fit_on: pool   # fitted on the pool it scores (labels never read); clean_set: on clean demos, the follow-up protocol only
