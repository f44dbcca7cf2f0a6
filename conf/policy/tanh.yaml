# tanh-bounded outputs on the training actions' range, as robomimic's BC (its actor squashes with tanh).
# Screened, not chosen (docs/decisions.md): stable, but no smaller seed spread than chunking.
defaults:
  - mlp
  - _self_

tanh: true   # the gripper command cannot sag past the demonstrated extremes by regression alone
