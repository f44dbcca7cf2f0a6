# @package _global_
# JIGSAWS (docs/jigsaws.md): 3 tasks x 2 labels (self-reported skill, GRS tertiles), every offline metric.
#   python -m study.audit -m +audit_sweep=jigsaws dataset.path=<JIGSAWS root>      (make jigsaws JIGSAWS_ROOT=...)
# Each (task, label) audit writes <outputs>/audit/jigsaws/<Task>_<label>/ (scores.csv with label and grs);
# `python -m study.report.jigsaws` and page 13 read them. JIGSAWS is for academic research only: keep
# the data and these outputs out of any repository.
defaults:
  - override /metric: all
  - override /rerun: "off"   # 40 trials of thousands of frames each: the recordings would add nothing to the tables

dataset:
  format: jigsaws
  name: jigsaws_${dataset.jigsaws_task}_${dataset.labels.target}
  jigsaws_missing: skip   # the mirror lacks Suturing_G001's kinematics: audit what is there, list what is not
  keep_fraction: 0.8
  labels:
    source: jigsaws

metric:
  members:
    # JIGSAWS's gripper angles are continuous (radians), not the 0-1 closure gripper timing thresholds: left
    # out unless given one, e.g. on the surgeon's right gripper command (action column 12):
    # 'metric.members.gripper_timing={_target_:study.metrics.gripper_timing.GripperTiming,signal:action,action_column:12,action_open:<rad>,action_closed:<rad>,open_threshold:0.5}'
    gripper_timing: null

hydra:
  sweep:
    dir: ${audit_dataset_dir:${paths.outputs},jigsaws}
    subdir: ${dataset.jigsaws_task}_${dataset.labels.target}
  sweeper:
    params:
      dataset.jigsaws_task: Suturing,Knot_Tying,Needle_Passing
      dataset.labels.target: skill,grs
