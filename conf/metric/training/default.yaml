# How a learned metric fits its small MLPs (`Training` in study/metrics/learned.py): one block for
# bc_loss, policy_disagreement and demo_score, composed into each one's defaults list as metric.training.
hidden: 128        # two hidden layers of 128: a [state, t] -> action map this small needs no more
epochs: 20.0       # passes over a model's rows; more fits the expert closer but memorises the noise it should expose
max_steps: 3000    # caps the cost on a huge pool (20 epochs of a 400-demo pool is ~1250 steps)
batch_size: 512    # rows per step for each model; all models of a metric step together
lr: 1.0e-3         # AdamW's usual rate for a small MLP over a short run
weight_decay: 0.0  # no shrinkage: the models are held out or bootstrapped, not regularised
