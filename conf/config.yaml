# One job = one (regime, metric, seed). Compose with e.g.
#   python -m study.run -m metric=knn,iforest regime=structural
defaults:
  - study_schema
  - sim: default
  - defects: default
  - regime: subtle
  - metric: knn
  - policy: mlp
  - scale: paper
  - rerun: save
  - _self_

seed: 42
threads: 1   # torch and BLAS threads per job: two joblib jobs then fill two cores without oversubscribing

paths:
  outputs: outputs

hydra:
  run:
    dir: ${project_path:${paths.outputs}}/runs/${regime.name}/${metric.name}/seed=${seed}
  sweep:
    dir: ${project_path:${paths.outputs}}/runs
    subdir: ${regime.name}/${metric.name}/seed=${seed}
  job:
    chdir: false
  callbacks:
    aggregate:
      _target_: study.pipeline.aggregate.AggregateOnMultirunEnd
      outputs: ${project_path:${paths.outputs}}
