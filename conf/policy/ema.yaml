# An exponential moving average of the weights is the policy (as diffusion_policy and ACT-style trainers do).
# Screened, not chosen (docs/decisions.md): indistinguishable from mlp; the cosine schedule already anneals the
# last steps, so the average and the last weights nearly coincide.
defaults:
  - mlp
  - _self_

ema_decay: 0.999   # averages the last ~1000 of 3000 steps: smooths the end of training's noise
