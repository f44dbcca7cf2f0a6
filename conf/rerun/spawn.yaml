# Stream to a live viewer (needs a display) and also save the file.
defaults:
  - rerun_schema
  - _self_

mode: spawn
