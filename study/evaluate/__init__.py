"""Stage 5, evaluation: a trained policy run closed loop on fresh episodes, stepped as one batch,
how each episode ends (success or one of four failure modes), and whether it opened the gripper
during the carry (the early-release signature)."""

from study.evaluate.control import ChunkExecutor, RecedingExecutor, controller
from study.evaluate.outcomes import FAILURE_MODES, SUCCESS, failure_shares, outcomes
from study.evaluate.rollouts import EvalConfig, Rollouts, eval_episodes, evaluate
from study.evaluate.signature import (
    carry_command,
    mechanism_fields,
    release_region_command,
    release_signature,
)

__all__ = [
    "FAILURE_MODES",
    "SUCCESS",
    "ChunkExecutor",
    "EvalConfig",
    "RecedingExecutor",
    "Rollouts",
    "carry_command",
    "controller",
    "eval_episodes",
    "evaluate",
    "failure_shares",
    "mechanism_fields",
    "outcomes",
    "release_region_command",
    "release_signature",
]
