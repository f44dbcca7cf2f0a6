# A held-out split of the N training demos chooses the training length (the checkpoint with the lowest held-out loss).
defaults:
  - mlp
  - _self_

holdout: 0.1      # 15 of the 150 demos are held out: enough rows (~1500) for a stable loss
eval_every: 100   # 30 checkpoints over 3000 steps
