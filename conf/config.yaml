# One job = one (regime, metric, seed). Compose with e.g.
#   python -m study.run -m metric=knn,iforest regime=structural
defaults:
  - study_schema
  - sim: rigid      # fingers stop at the block, as a parallel gripper's (docs/decisions.md); sim=compliant is the compliant model
  - defects: default
  - testbed: numpy  # after defects: a testbed may set the injectors' options it reads in its own units (fetch.yaml)
  - task: pick_place  # what the testbed's world is asked to do (conf/task/)
  - regime: subtle
  - metric: knn
  - policy: chunk    # ACT chunking: the most stable learner on clean demos (docs/decisions.md); policy=mlp is the paper's
  - rerun: save
  - scale: paper   # after rerun: a scale sets its own recording caps (smoke logs 40 demos, not 400)
  - reading: ours  # last: a reading sets defects and sim options (conf/reading/; ours sets none)
  - _self_
  - override hydra/sweeper: study   # the basic sweeper, composing each job once under the batched launcher

seed: 42
threads: 1   # torch and BLAS threads per job: two joblib jobs then fill two cores without oversubscribing

paths:
  outputs: outputs

evaluation:
  seed_offset: 1000003   # episode i draws from stream (seed, 1000003, i): apart from the demos', so none replays a demo

detection:
  length_control: none   # whole demos, as the paper scores them; truncate: only the first truncate_t steps (docs/decisions.md, episode length)
  truncate_t: null       # steps a truncating metric sees (>= 2, or auto): set it with length_control=truncate
  clean_set: 50          # clean demos a metric with fit_on=clean_set is fitted on (the follow-up protocol's 50)

hydra:
  # A job's folder is derived from every choice that changes its result (study/pipeline/variant.py):
  #   runs/<scale>/<regime>/<metric>/[<variant>/]seed=<seed>, so different jobs never share one.
  run:
    dir: ${project_path:${paths.outputs}}/${job_subdir:}
  sweep:
    dir: ${project_path:${paths.outputs}}
    subdir: ${job_subdir:}
  output_subdir: null   # the job writes its own config.yaml once the config is accepted, never before
  job:
    chdir: false
  callbacks:
    reject:      # a single run's bad config is refused before Hydra makes its job folder
      _target_: study.pipeline.run.RejectBeforeRun
    aggregate:
      _target_: study.pipeline.aggregate.AggregateOnMultirunEnd
      outputs: ${project_path:${paths.outputs}}
