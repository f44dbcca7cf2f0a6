# Rigid contact: the fingers stop at the block, so while it is held the closure reads the block's
# width (contact_closure) whatever the command above it -- what a parallel gripper's encoder reports.
defaults:
  - compliant
  - _self_

gripper: rigid   # a held block pins the closure; only opening below contact lets it go
