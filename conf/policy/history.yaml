# The paper's MLP on a short observation history: averages the per-step perception noise.
defaults:
  - mlp
  - _self_

history: 4   # this step and the 3 before (0.2 s): four draws of the 3 cm block-estimate noise
