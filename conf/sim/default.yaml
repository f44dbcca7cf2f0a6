# The compliant gripper's former option name: `sim=default` composes exactly `sim=compliant`, so old
# commands still run; a job folder named `sim=default` is read as `sim=compliant` (study/pipeline/variant.py).
defaults:
  - compliant
  - _self_
