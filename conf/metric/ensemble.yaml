# Mean of the rank-normalised per-demo signal metrics; inherits entropy's sign.
_target_: study.metrics.ensemble.Ensemble
name: ensemble
members: [smoothness, entropy, length, iforest]   # the metrics judging a demo's own motion, equal weight
rate_hz: ${reciprocal:${oc.select:testbed.dt,${sim.dt}}}   # passed to smoothness: sample rate of the demos
seed: ${seed}                                     # passed to iforest: follows the job seed
