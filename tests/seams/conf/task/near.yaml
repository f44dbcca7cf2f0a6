# A toy task (tests/seams/toy_task.py): the seam's test (tests/test_seams.py).
_target_: tests.seams.toy_task.Near
name: near
options:
  shift: 0.1
