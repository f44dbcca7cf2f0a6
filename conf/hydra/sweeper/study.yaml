# Hydra's basic sweeper, less its second composing of every job under the batched launcher
# (hydra_plugins/study_batched_launcher/sweeper.py); a file here, so the compose API finds it too.
defaults:
  - basic

_target_: hydra_plugins.study_batched_launcher.sweeper.StudySweeper
