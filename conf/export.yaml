# Write a study pool (the same pool `python -m study.run` trains on) as LeRobot v3.0 and robomimic files:
#   python -m study.export regime=subtle seed=42 scale=paper
# The groups are the study's, so the pool of (regime, defects, sim, scale.pool_size, seed) is identical.
defaults:
  - export_schema
  - sim: rigid      # the study's default gripper (conf/config.yaml), so the pool is the one it trains on
  - defects: default
  - testbed: numpy   # after defects, as in conf/config.yaml; only a testbed that declares pool_files exports
  - task: pick_place
  - regime: subtle
  - policy: chunk      # unused here; composed so that scale groups (which also set policy, rerun) apply
  - scale: paper
  - rerun: "off"
  - override hydra/job_logging: stdout
  - _self_

seed: 42

paths:
  outputs: outputs

export:
  formats: [lerobot, robomimic]
  episodes_per_file: 100   # LeRobot data files hold several episodes each (lerobot sizes them at 100 MB)
  chunks_size: 1000        # files per LeRobot chunk folder: lerobot's default

hydra:
  output_subdir: null
  run:
    dir: ${export_dir:}   # layout.export_dir: <pool>[-<variant>], the variant of its physics and defects
  job:
    chdir: false
