"""Range checks of config values, with one message format: the key, the value, what is allowed.

Every stage's config dataclass calls these in `__post_init__`, so a bad value
fails when the job is built, before any work, naming the key a user types.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np


class ConfigError(ValueError):
    """A config value out of its allowed range."""


def require(ok: bool, key: str, value: object, allowed: str) -> None:
    """Raise `ConfigError` naming `key` (as typed on the command line) unless `ok`."""
    if not ok:
        raise ConfigError(f"{key}={value!r} is out of range: allowed {allowed}")


def require_int(key: str, value: object, low: int, high: int | None = None) -> int:
    """`value` as an int if it is integral and in [low, high], else a `ConfigError`. A bool is refused:
    Python counts True as 1, so `metric.k=true` would run as k=1 without a word."""
    allowed = f"integers >= {low}" if high is None else f"integers {low}..{high}"
    number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    integral = number and float(value).is_integer()
    require(integral and low <= value and (high is None or value <= high), key, value, allowed)
    return int(value)


def require_all(prefix: str, obj: object, rules: Mapping[str, tuple[bool, str]]) -> None:
    """Apply `require` to each `field: (ok, allowed)` of a config dataclass named `prefix`."""
    for field, (ok, allowed) in rules.items():
        require(ok, f"{prefix}.{field}", getattr(obj, field), allowed)


def is_index(value: object) -> bool:
    """True for an integral value >= 0 (an int, or a float such as 3.0 from a YAML file)."""
    integral = isinstance(value, (int, float, np.integer, np.floating)) and float(value).is_integer()
    return integral and value >= 0
