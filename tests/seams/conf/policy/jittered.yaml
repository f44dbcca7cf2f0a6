# A toy policy class (tests/seams/toy_policy.py) on the default learner: the seam's test (tests/test_seams.py).
defaults:
  - chunk
  - _self_

objective: "tests.seams.toy_policy:JitteredBC"
