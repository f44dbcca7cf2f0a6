# Minus the held-out per-step action error of a small BC model cross-fitted over k folds of demos.
_target_: study.metrics.bc_loss.BCLoss
name: bc_loss
folds: 5           # each model trains on 80% of the demos: close to the whole pool, still held out
hidden: 128        # two hidden layers of 128: a [state, t] -> action map this small needs no more
epochs: 20.0       # passes over a fold's rows; more fits the expert closer but memorises the noise it should expose
max_steps: 3000    # caps the cost on a huge pool (20 epochs of a 400-demo pool is ~1250 steps)
batch_size: 512    # rows per step for each fold's model; all folds step together
lr: 1.0e-3         # AdamW's usual rate for a small MLP over a short run
seed: ${seed}      # folds, initialisation and minibatches follow the job seed
