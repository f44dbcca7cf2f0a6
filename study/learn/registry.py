"""The policy-class registry: a learner's network is one class declared once, under its objective.

A policy class registers with `@register_policy` and its `objective` name (`policy.objective`);
one of a user's own is named by its import path, `policy.objective=<module>:<Class>` (its YAML,
conf/policy/<name>.yaml, says so), imported wherever the class is needed, worker processes included.
The stacked trainer (`study.learn.batched`) asks the class what it trains on, never its name:
- `training_pairs(seeds, config)`: None (the frames and action chunks as they are) or a callable that
  turns K policies' (frames, chunks) batches into (network inputs, targets) from each one's stream;
- `held_out_pairs(x, y, seed, config)`: the same for a held-out split, drawn once;
- `bounded`: whether the outputs may be squashed by tanh (`policy.tanh`).
Its `net` must be a Linear/ReLU `nn.Sequential` (what `StackedNet` stacks), checked when it is built.
"""

from __future__ import annotations

from typing import Any, TypeVar

from torch import nn

from study.registries import add_declared, registered

T = TypeVar("T", bound=type)
_REGISTRY: dict[str, type] = {}
_METHODS = ("training_pairs", "held_out_pairs", "sampler", "flops_per_sample")


def register_policy(cls: T) -> T:
    """Class decorator: register a policy class under the `objective` it declares."""
    missing = [m for m in _METHODS if not callable(getattr(cls, m, None))]
    if missing or not isinstance(getattr(cls, "bounded", None), bool):
        raise TypeError(
            f"{cls.__name__}: a policy class defines {', '.join(_METHODS)} and bounded: ClassVar[bool] "
            "(study.learn.registry)"
        )
    add_declared(_REGISTRY, cls, cls, "policy class", "objective")
    return cls


def registered_policies() -> tuple[str, ...]:
    return tuple(_REGISTRY)


def policy_class(objective: str) -> type:
    """The class registered under `objective`, or the one a `<module>:<Class>` path names (imported)."""
    if objective in _REGISTRY:
        return _REGISTRY[objective]
    if ":" in objective:
        return registered(
            objective,
            "policy.objective",
            lambda c: _REGISTRY.get(getattr(c, "objective", None)) is c,
            "decorate its class with @study.learn.registry.register_policy",
        )
    raise ValueError(
        f"policy.objective={objective!r} is out of range: allowed {' | '.join(_REGISTRY)}, "
        "or <module>:<Class> for a policy class of your own"
    )


def check_stackable(policy: Any) -> None:
    """A built policy's network is what `StackedNet` stacks: Linear and ReLU layers in a Sequential."""
    net = getattr(policy, "net", None)
    if not isinstance(net, nn.Sequential) or not all(isinstance(m, nn.Linear | nn.ReLU) for m in net):
        raise TypeError(
            f"{type(policy).__name__}.net must be an nn.Sequential of Linear and ReLU layers: "
            "the stacked trainer trains K such networks as one"
        )
