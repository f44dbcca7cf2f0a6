"""Stage 4, the downstream judge: curation (keep, sample N), behaviour cloning, batched rollouts."""

from study.learn.curation import (
    CurationConfig,
    keep_top,
    n_kept,
    oracle_scores,
    rank_demos,
    resolve_keep_fraction,
    sample_training,
)
from study.learn.policy import MLPPolicy, PolicyConfig, TrainResult, train_policy
from study.learn.rollouts import Rollouts, eval_episodes, evaluate

__all__ = [
    "CurationConfig",
    "MLPPolicy",
    "PolicyConfig",
    "Rollouts",
    "TrainResult",
    "eval_episodes",
    "evaluate",
    "keep_top",
    "n_kept",
    "oracle_scores",
    "rank_demos",
    "resolve_keep_fraction",
    "sample_training",
    "train_policy",
]
