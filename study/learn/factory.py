"""The policy classes by `PolicyConfig.objective`: one owner of which network a learner builds."""

from __future__ import annotations

import numpy as np

from study.learn.flow import FlowPolicy
from study.learn.policy import FLOW, REGRESSION, MLPPolicy, PolicyConfig

Policy = MLPPolicy | FlowPolicy
POLICY_CLASSES: dict[str, type[Policy]] = {REGRESSION: MLPPolicy, FLOW: FlowPolicy}


def build_policy(obs: np.ndarray, actions: np.ndarray, config: PolicyConfig) -> Policy:
    """The untrained policy of `config.objective`, normalisers fitted to obs (n, d_o) and actions (n, d_a)."""
    return POLICY_CLASSES[config.objective](obs, actions, config)
