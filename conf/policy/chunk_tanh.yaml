# Action chunks with temporal ensembling (conf/policy/chunk.yaml) and tanh-bounded outputs (tanh.yaml).
# Screened, not chosen (docs/decisions.md): no smaller seed spread than chunk alone, one component more.
defaults:
  - chunk
  - _self_

tanh: true   # both remedies together: smooth executed actions, and a command bounded to the demos' range
