"""A job's variant: what sets it apart from the defaults, as a readable folder name.

The folder of a job is `runs/<scale>/<regime>/<metric>/[<variant>/]seed=<seed>`.
The variant lists every group choice and every value that differs from what the
defaults list composes for the same (scale, regime, metric) choices, so two jobs
whose results can differ never share a folder, and a default job has none:

    policy=chunked,sim.gripper=rigid,regime.contamination=0.2

Values that are interpolations (`metric.seed: ${seed}`) follow other values
already compared, and are not listed twice.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator, Mapping
from functools import cache, lru_cache
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

from study.pipeline.searchpath import CONF, option_file

# The sections whose values shape a job's numbers.
SECTIONS = ("sim", "defects", "policy", "curation", "regime", "metric", "scale", "reading", "evaluation")
TOP_LEVEL = ("stage",)  # top-level values that shape them too
IN_PATH = {"regime.name", "metric.name", "scale.name", "reading.name"}  # folder names, or named
NAMED = ("sim", "defects", "policy", "reading")  # groups whose non-default choice is named in the variant
MAX_LENGTH = 120  # longer variants keep their start and end in a hash


@cache
def default_choices() -> dict[str, str]:
    """The option each group takes in `conf/config.yaml`'s defaults list (Hydra's own groups, which it
    overrides, shape no number)."""
    defaults = OmegaConf.load(CONF / "config.yaml").defaults
    return {
        str(k): str(v)
        for item in defaults
        if isinstance(item, DictConfig)
        for k, v in item.items()
        if not str(k).startswith("override ")
    }


def _option(group: str, choice: str) -> DictConfig:
    """A group option's values; one that extends another of its group (`defaults: [default, _self_]`,
    as conf/sim/rigid.yaml does) gets that one's values first."""
    node = OmegaConf.load(option_file(group, choice))  # conf/ or a hydra.searchpath entry
    bases = [str(b) for b in node.pop("defaults", []) if str(b) != "_self_"]
    return OmegaConf.merge(*(_option(group, b) for b in bases), node) if bases else node


def _group_file(group: str, choice: str) -> DictConfig:
    """A group option's YAML with its own defaults list applied (options of the same group it
    extends, e.g. `policy/chunk.yaml` on `mlp`), placed where it lands: at the root for
    `# @package _global_` files, else under the group's key."""
    path = option_file(group, choice)
    node = _option(group, choice)
    return (
        node
        if path.read_text().lstrip().startswith("# @package _global_")
        else OmegaConf.create({group: node})
    )


def choices_of(cfg: DictConfig, runtime: Mapping[str, Any] | None = None) -> dict[str, str]:
    """Each group's chosen option: Hydra's runtime record if given, else the defaults and the names."""
    if runtime is not None:
        return {g: str(runtime[g]) for g in default_choices() if runtime.get(g)}
    named = {g: str(cfg[g].name) for g in ("regime", "metric", "scale", "reading") if g in cfg}
    return default_choices() | named


def baseline(cfg: DictConfig, choices: Mapping[str, str], schema: type) -> DictConfig:
    """What the defaults list composes for these group choices (and this seed), read-only: each
    distinct (choices, seed, paths) is composed once per process, as a sweep asks for it per job."""
    paths = json.dumps(OmegaConf.to_container(cfg.paths, resolve=True), sort_keys=True)
    return _baseline(tuple(choices.items()), schema, cfg.seed, paths)


@lru_cache(maxsize=256)
def _baseline(choices: tuple[tuple[str, str], ...], schema: type, seed: int, paths: str) -> DictConfig:
    base = OmegaConf.merge(_composed(choices, schema), {"seed": seed, "paths": json.loads(paths)})
    OmegaConf.set_readonly(base, True)
    return base


@cache
def _composed(choices: tuple[tuple[str, str], ...], schema: type) -> DictConfig:
    """The schema and the chosen group files, merged (the costly part, shared by every seed)."""
    base = OmegaConf.merge(OmegaConf.structured(schema), *(_group_file(g, c) for g, c in choices))
    OmegaConf.set_readonly(base, True)
    return base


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


def differences(cfg: DictConfig, choices: Mapping[str, str], schema: type) -> dict[str, str]:
    """`group: choice` for non-default options, then `key: value` for values unlike the baseline."""
    defaults = default_choices()
    named = {g: choices[g] for g in NAMED if g in choices and choices[g] != defaults.get(g)}
    base = baseline(cfg, choices, schema)
    changed = {k: _text(cfg[k]) for k in TOP_LEVEL if k in cfg and _text(cfg[k]) != _text(base[k])}
    for section in SECTIONS:
        reference = {k: v for k, v, _ in _leaves(base[section], section)}
        for key, value, derived in _leaves(cfg[section], section):
            if key in IN_PATH or derived:
                continue
            if key not in reference or _text(reference[key]) != _text(value):
                changed[key] = _text(value)
    return named | changed


def variant_name(parts: Mapping[str, str]) -> str:
    """The folder segment for `differences`: readable, '/'-free, and bounded in length."""
    text = ",".join(f"{k}={v}" for k, v in parts.items()).replace("/", "_").replace(" ", "")
    if len(text) <= MAX_LENGTH:
        return text
    digest = hashlib.sha256(text.encode()).hexdigest()[:10]
    return f"{text[: MAX_LENGTH - 12]}~{digest}"
