# Action chunks with temporal ensembling (conf/policy/chunk.yaml) on a short history (history.yaml).
# Screened, not chosen (docs/decisions.md): clean success above 90%, too near the ceiling to see a curation help.
defaults:
  - chunk
  - _self_

history: 4   # four frames in, ten actions out: the two remedies against perception noise together
