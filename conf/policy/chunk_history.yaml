# Action chunks with temporal ensembling (conf/policy/chunk.yaml) on a short history (history.yaml).
defaults:
  - chunk
  - _self_

history: 4   # four frames in, ten actions out: the two remedies against perception noise together
