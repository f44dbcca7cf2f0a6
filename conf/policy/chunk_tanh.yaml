# Action chunks with temporal ensembling (conf/policy/chunk.yaml) and tanh-bounded outputs (tanh.yaml).
defaults:
  - chunk
  - _self_

tanh: true   # both remedies together: smooth executed actions, and a command bounded to the demos' range
