# The paper-literal learner (policy=mlp): a three-layer MLP from one observation to one action
# (study/learn/policy.py), trained by MSE (study/learn/train.py). Kept selectable, not the default:
# its clean-demo success spreads over tens of points between training seeds (docs/decisions.md, the instrument).
hidden: 256         # two hidden layers of 256: ample for an 11-D -> 7-D map
lr: 3.0e-4          # AdamW; 1e-3 memorises the per-step perception noise and drops clean success sharply
weight_decay: 0.0   # no extra regularisation: the learning rate and step count already avoid overfitting
batch_size: 512     # 512 rows per step: same generalisation as 256 in a seed check, and the matmuls run ~15% closer to peak
steps: 3000        # 100 epochs of the 15k training samples: the loss has flattened by then
warmup_steps: 100   # a short warm-up keeps the first steps from overshooting
std_floor: 1.0e-3   # never divide by a near-zero std (rotation channels can be constant)
history: 1          # the paper's MLP sees this step's observation only
chunk: 1            # and predicts this step's action only
ensemble_decay: 0.01  # unused with chunk 1; ACT's m where chunks overlap
tanh: false         # unbounded linear outputs, as the paper
ema_decay: 0.0      # the last weights are the policy
holdout: 0.0        # every one of the N demos trains; the step count is fixed
eval_every: 100     # unused without a held-out split
precision: auto     # bf16 matmuls where this CPU measures them >= 1.5x faster than fp32 (AMX, AVX512_BF16), else fp32 (docs/decisions.md, mixed precision)
