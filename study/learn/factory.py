"""The one place a learner's network is built: the registered policy class of `PolicyConfig.objective`."""

from __future__ import annotations

import numpy as np

from study.learn.flow import FlowPolicy
from study.learn.policy import MLPPolicy, PolicyConfig
from study.learn.registry import check_stackable, policy_class

Policy = MLPPolicy | FlowPolicy  # the study's own; a user's class is any registered one


def build_policy(obs: np.ndarray, actions: np.ndarray, config: PolicyConfig) -> Policy:
    """The untrained policy of `config.objective`, normalisers fitted to obs (n, d_o) and actions (n, d_a)."""
    policy = policy_class(config.objective)(obs, actions, config)
    check_stackable(policy)
    return policy
