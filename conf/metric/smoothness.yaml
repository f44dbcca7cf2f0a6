# Spectral arc length of the end-effector speed (Balasubramanian et al. 2015).
_target_: study.metrics.smoothness.Smoothness
name: smoothness
rate_hz: ${reciprocal:${oc.select:testbed.dt,${sim.dt}}}   # sampled at the demos' control rate (the audit's: sim.dt)
padlevel: 4               # zero-pad to 2^(ceil(log2 N) + 4) bins, the paper's spectral resolution
fc: 10.0                  # the paper's 10 Hz ceiling on human movement; capped at Nyquist (10 Hz at 20 Hz)
amp_th: 0.05              # the paper's adaptive cut: ignore spectrum below 5 % of its peak (noise floor)
ee_columns: [0, 1, 2]     # end-effector position columns of the state vector
