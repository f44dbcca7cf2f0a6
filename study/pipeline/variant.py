"""A job's variant: what sets it apart from the defaults, as a readable folder name.

The folder of a job is `runs/<scale>/<regime>/<metric>/[<variant>/]seed=<seed>`.
The variant lists every group choice and every value that differs from what the
defaults list composes for the same (scale, regime, metric) choices, so two jobs
whose results can differ never share a folder, and a default job has none:

    policy=chunked,sim.gripper=rigid,regime.contamination=0.2

Values that are interpolations (`metric.seed: ${seed}`) follow other values
already compared, and are not listed twice. This module compares configs; the
baseline it compares with is composed by Hydra (`study.pipeline.config.job_variant`).
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Iterator, Mapping
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

from study.metrics import NO_CURATION

# The sections whose values shape a job's numbers.
SECTIONS = (
    "testbed",
    "task",
    "sim",
    "defects",
    "policy",
    "curation",
    "regime",
    "metric",
    "scale",
    "reading",
    "evaluation",
    "detection",
)
# The sections whose values shape an exported pool (`python -m study.export`): no policy, metric or
# evaluation; scale.pool_size is in the export's folder name already.
POOL_SECTIONS = ("testbed", "task", "sim", "defects", "regime")
TOP_LEVEL = ("stage",)  # top-level values that shape them too
IN_PATH = {
    "regime.name",
    "metric.name",
    "scale.name",
    "reading.name",
    "testbed.name",
    "task.name",
}  # or named
# groups whose non-default choice is named in the variant
NAMED = ("testbed", "task", "sim", "defects", "policy", "reading")
MAX_LENGTH = 120  # longer variants keep their start and end in a hash
# Options renamed since folders were first written: the old name composes the same config
# (conf/sim/default.yaml) and an old folder's variant reads as the new one's.
RENAMED: dict[str, dict[str, str]] = {"sim": {"default": "compliant"}}


def choices_of(
    cfg: DictConfig, runtime: Mapping[str, Any] | None, defaults: Mapping[str, str]
) -> dict[str, str]:
    """Each group's chosen option: Hydra's runtime record if given, else the defaults and the names."""
    if runtime is not None:
        return {g: current_choice(g, str(runtime[g])) for g in defaults if runtime.get(g)}
    named = {g: str(cfg[g].name) for g in ("regime", "metric", "scale", "reading") if g in cfg}
    return dict(defaults) | named


def current_choice(group: str, choice: str) -> str:
    """A group's option under its current name (`sim=default` is `sim=compliant`)."""
    return RENAMED.get(group, {}).get(choice, choice)


def current_variant(variant: str) -> str:
    """A folder's variant with renamed options under their current names, in place."""
    parts = [p for p in re.split(r",(?![^\[]*\])", variant) if p]
    named = []
    for part in parts:
        key, _, value = part.partition("=")
        named.append(f"{key}={current_choice(key, value)}" if key in RENAMED else part)
    return ",".join(named)


def _leaves(node: Any, prefix: str) -> Iterator[tuple[str, Any, bool]]:
    """(dotted key, resolved value, is an interpolation) for every leaf under `node`."""
    if isinstance(node, DictConfig):
        for key in node:
            child = node._get_node(key)
            if isinstance(child, DictConfig | ListConfig):
                yield from _leaves(child, f"{prefix}.{key}")
            else:
                yield f"{prefix}.{key}", node[key], OmegaConf.is_interpolation(node, key)
    else:
        yield prefix, OmegaConf.to_container(node, resolve=True), False


def _text(value: Any) -> str:
    if isinstance(value, list | tuple):
        return "[" + ",".join(_text(v) for v in value) + "]"
    return format(value, "g") if isinstance(value, float) else str(value)


def differences(
    cfg: DictConfig,
    base: DictConfig,
    choices: Mapping[str, str],
    defaults: Mapping[str, str],
    sections: tuple[str, ...] = SECTIONS,
) -> dict[str, str]:
    """`group: choice` for non-default options, then `key: value` for values of `cfg` unlike `base`'s
    (what the defaults list composes for the same choices), within `sections` (an export's pool is
    shaped by fewer of them than a job)."""
    named = {g: choices[g] for g in NAMED if g in sections and g in choices and choices[g] != defaults.get(g)}
    top = [k for k in TOP_LEVEL if sections == SECTIONS]
    changed = {k: _text(cfg[k]) for k in top if k in cfg and _text(cfg[k]) != _text(base[k])}
    for section in sections:
        reference = {k: v for k, v, _ in _leaves(base[section], section)}
        for key, value, derived in _leaves(cfg[section], section):
            if key in IN_PATH or derived:
                continue
            if key not in reference or _text(reference[key]) != _text(value):
                changed[key] = _text(value)
    return named | changed


DETECT = "detect"  # study.pipeline.config's stage that stops after scoring (config imports this module)


def ignored(cfg: DictConfig) -> tuple[str, ...]:
    """The option prefixes a job reads nothing of: they name no folder and key no hash, so they make no
    second folder of the same job. `metric=none` keeps every demo (curation.*); `stage=detect`
    trains no policy (policy=..., policy.*)."""
    skipped = ("curation",) if str(cfg.metric.name) == NO_CURATION else ()
    return skipped + (("policy",) if str(cfg.get("stage")) == DETECT else ())


def without(values: Mapping[str, Any], prefixes: tuple[str, ...]) -> dict[str, Any]:
    """`values` less every key that is one of `prefixes` or lies under one (`policy`, `policy.lr`)."""
    return {k: v for k, v in values.items() if not any(k == p or k.startswith(p + ".") for p in prefixes)}


def variant_name(parts: Mapping[str, str]) -> str:
    """The folder segment for `differences`: readable, '/'-free, and bounded in length."""
    text = ",".join(f"{k}={v}" for k, v in parts.items()).replace("/", "_").replace(" ", "")
    if len(text) <= MAX_LENGTH:
        return text
    digest = hashlib.sha256(text.encode()).hexdigest()[:10]
    return f"{text[: MAX_LENGTH - 12]}~{digest}"


def variant_keys(variant: str) -> set[str]:
    """The keys a variant names: 'regime.contamination=0.1,stage=detect' -> both; a list value
    ('defects.truncation_keep=[0.3,0.4]') keeps its commas."""
    return {part.split("=", 1)[0] for part in re.split(r",(?![^\[]*\])", variant) if part}
