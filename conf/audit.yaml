# Audit a dataset of your own: per-episode scores, a keep-list, and the export its tools take.
#   python -m study.audit dataset.format=lerobot dataset.path=PATH metric=knn
#   python -m study.audit -m dataset.format=robomimic dataset.path=FILE.hdf5 metric=knn,iforest,alignment
#   python -m study.audit dataset.format=robomimic dataset.path=FILE.hdf5 metric=all   # every offline metric
defaults:
  - audit_schema
  - metric: knn
  - rerun: save
  - override hydra/job_logging: stdout   # console only: a rejected dataset leaves no file behind
  - _self_

seed: 42     # iforest's trees and knn's reference subset (> 10^4 episodes) follow it; the study's default
threads: 1   # BLAS threads per audit, so the jobs of a sweep never oversubscribe the cores
# report.html beside the results (on | off); $DEMO_AUDIT_REPORT sets the default (the tests set it off)
report: ${oc.env:DEMO_AUDIT_REPORT,on}

paths:
  outputs: outputs   # relative paths are taken from the project root, as for study.run

dataset:
  format: lerobot    # lerobot (a v3.0 dataset folder) | robomimic (an .hdf5 file) | jigsaws (a JIGSAWS root)
  path: ???          # relative paths are taken from the working directory
  name: null         # the output folder's name; null: the folder or file name without its suffix and a short
                     # hash of its resolved path and read options (low_dim-3fa9c1): two files never share one
  state: null        # feature name(s) concatenated into the state; null: observation.state | every low-dim obs/<key>
  action: null       # feature name(s) of the action; null: action | actions
  fps: null          # frames per second; null: the dataset's (info.json fps, env_args control_freq)
  keep_fraction: 0.8 # keep the best 80%: a first pass that drops the worst fifth; set it to your budget
  xyz_columns: null  # state columns drawn as 3-D paths in the recording; null: the first three
  jigsaws_task: null     # format=jigsaws: Suturing | Knot_Tying | Needle_Passing (docs/jigsaws.md)
  jigsaws_missing: null  # format=jigsaws: null (error) | skip: leave out labelled trials without kinematics
  labels:
    source: none     # none | filter_keys (robomimic mask/<key>) | csv (columns episode_id, label) | jigsaws (meta file)
    keys: [better, okay, worse]   # the filter keys that are labels: robomimic's multi-human operator grades
    csv: null
    positive: null   # good demos; null: [better, clean] ("better" operators of robomimic MH, "clean" study
                     # exports), or [E] under source=jigsaws target=skill (the self-reported experts)
    target: skill    # source=jigsaws: skill (E/I/N) | grs (GRS tertiles worse/okay/better)
    grs_threshold: null   # target=grs: better = GRS above it, worse = at or below; null: the task's tertiles

detection:
  length_control: none   # whole episodes; truncate: every metric scores only the first truncate_t steps of each
  truncate_t: null       # steps with length_control=truncate: the shortest good episode's length removes length as a cue
  clean_set: 50          # unused by an audit: it has no clean set (metric.fit_on stays pool)

sim:
  dt: ${reciprocal:${dataset.fps}}   # metrics read a sample rate as 1 / sim.dt: here the dataset's frame period

export:
  robomimic: copy               # mask/<filter_key> goes into a copy (curated.hdf5) | in_place | off
  filter_key: audit_{metric}    # {metric}: the metric's name, so metric=all writes one mask per metric
  # One curated copy per audited file, beside the metric folders: every audit of the file adds its masks.
  copy_to: ${curated_copy:${paths.outputs},${dataset_folder:}}

hydra:
  output_subdir: null           # no .hydra folder: config.yaml is written beside the results, once they exist
  # <outputs>/audit/<dataset>/<metric>/: the folders are study.pipeline.layout's (audit_dir, ...)
  run:
    dir: ${audit_dir:${paths.outputs},${dataset_folder:},${metric.name}}
  sweep:
    dir: ${audit_dataset_dir:${paths.outputs},${dataset_folder:}}
    subdir: ${metric.name}   # the metric's folder in the dataset's: layout.audit_dir (a test holds them equal)
  job:
    chdir: false
  callbacks:
    audit_sweep:   # a sweep runs every audit, then exits 1 if one failed; a sweep that wrote nothing leaves nothing
      _target_: study.audit.sweep.AuditSweep
      outputs: ${project_path:${paths.outputs}}
