# The paper's MLP on a short observation history: averages the per-step perception noise.
# Screened, not chosen (docs/decisions.md): a wide seed spread on the rigid gripper, and clean success near
# the ceiling on the others.
defaults:
  - mlp
  - _self_

history: 4   # this step and the 3 before (0.2 s): four draws of the 3 cm block-estimate noise
