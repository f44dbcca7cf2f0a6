"""Stage 5, evaluation: a trained policy run closed loop on fresh episodes, stepped as one batch,
and how each episode ends (success or one of four failure modes)."""

from study.evaluate.control import ChunkExecutor, controller
from study.evaluate.outcomes import FAILURE_MODES, SUCCESS, failure_shares, outcomes
from study.evaluate.rollouts import EvalConfig, Rollouts, eval_episodes, evaluate

__all__ = [
    "FAILURE_MODES",
    "SUCCESS",
    "ChunkExecutor",
    "EvalConfig",
    "Rollouts",
    "controller",
    "eval_episodes",
    "evaluate",
    "failure_shares",
    "outcomes",
]
