# The default learner (conf/config.yaml): action chunking with temporal ensembling (ACT, Zhao et al.
# 2023) on the paper's MLP. Chosen by the instrument criteria (docs/decisions.md): among the options whose clean
# success lies in [50, 90]%, the smallest between-seed sd, and the fewest components among ties.
defaults:
  - mlp
  - _self_

chunk: 10             # 10 actions (0.5 s at 20 Hz) per query: a grasp or a lift fits in one chunk
ensemble_decay: 0.01  # ACT's m: every step averages the overlapping chunks, the oldest weighing most
