# A held-out split of the N training demos chooses the training length (the checkpoint with the lowest
# held-out loss). Screened, not chosen (docs/decisions.md): the held-out loss still falls at the last step, so it
# picks the full length and only trains on fewer demos than the protocol's N.
defaults:
  - mlp
  - _self_

holdout: 0.1      # 15 of the 150 demos are held out: enough rows (~1500) for a stable loss
eval_every: 100   # 30 checkpoints over 3000 steps
