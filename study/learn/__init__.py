"""Stage 4, the downstream judge's learning: curation (keep, sample N) and the policy (behaviour
cloning, or the flow-matching `policy=diffusion`), its training loop and schedules. Running the
trained policy is the next stage, `study.evaluate`."""

from study.learn.batched import train_policy
from study.learn.curation import (
    CurationConfig,
    keep_top,
    n_kept,
    oracle_scores,
    rank_demos,
    resolve_keep_fraction,
    sample_training,
)
from study.learn.factory import Policy, build_policy
from study.learn.flow import FlowPolicy
from study.learn.policy import MLPPolicy, PolicyConfig
from study.learn.train import TrainResult

__all__ = [
    "CurationConfig",
    "FlowPolicy",
    "MLPPolicy",
    "Policy",
    "PolicyConfig",
    "TrainResult",
    "build_policy",
    "keep_top",
    "n_kept",
    "oracle_scores",
    "rank_demos",
    "resolve_keep_fraction",
    "sample_training",
    "train_policy",
]
