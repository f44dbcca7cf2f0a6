# Demo-SCORE (Chen et al. 2025): a classifier of the pool policy's rollout success, averaged over a demo's states.
defaults:
  - training: default   # metric.training: the learned metrics' one block; the classifier's own sizes below
  - _self_

_target_: study.metrics.demo_score.DemoScore
name: demo_score
n_rollouts: 100     # twice the job's 50 evaluation episodes: the classifier needs both outcomes in number
n_neighbours: 5     # the sampled nearest-neighbour policy draws among 5 pool steps: multimodal, still local
training:
  hidden: 64          # a small classifier: it must not memorise a hundred rollouts
  epochs: 5.0         # few passes over the rollout states, for the same reason (Demo-SCORE stops early)
  weight_decay: 0.01  # a little shrinkage against over-fitting the rollouts
seed: ${seed}       # the classifier's initialisation and minibatches; the rollouts draw from the job's env handle
