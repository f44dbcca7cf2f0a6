"""Stage 4, the downstream judge: curation (keep, sample N), behaviour cloning, batched rollouts
and how each evaluation episode ends."""

from study.learn.batched import train_policy
from study.learn.control import ChunkExecutor, controller
from study.learn.curation import (
    CurationConfig,
    keep_top,
    n_kept,
    oracle_scores,
    rank_demos,
    resolve_keep_fraction,
    sample_training,
)
from study.learn.outcomes import FAILURE_MODES, failure_shares, outcomes
from study.learn.policy import MLPPolicy, PolicyConfig
from study.learn.rollouts import Rollouts, eval_episodes, evaluate
from study.learn.train import TrainResult

__all__ = [
    "FAILURE_MODES",
    "ChunkExecutor",
    "CurationConfig",
    "MLPPolicy",
    "PolicyConfig",
    "Rollouts",
    "TrainResult",
    "controller",
    "eval_episodes",
    "evaluate",
    "failure_shares",
    "keep_top",
    "n_kept",
    "oracle_scores",
    "outcomes",
    "rank_demos",
    "resolve_keep_fraction",
    "sample_training",
    "train_policy",
]
