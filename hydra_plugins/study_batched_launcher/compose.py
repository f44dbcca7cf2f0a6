"""A sweep's job configs, Hydra's composition done once per defaults tree.

Hydra composes each job of a sweep from scratch (`load_sweep_config`: the defaults tree, every
YAML, the merge), about 0.25 CPU s a job here, although most jobs of a sweep differ from another
only in plain values: the seed, a contamination rate. Such a change selects no config and so
leaves the defaults tree as it is, and Hydra applies it after the merge
(`ConfigLoaderImpl._apply_overrides_to_config`). So a job whose overrides differ from an
already composed one's only in the values of the same plain keys is that config with its own
values applied, the way Hydra applies them, and its own override record (`hydra.overrides.task`,
`hydra.job.override_dirname`) written the way Hydra writes it. `tests/test_launcher.py` checks
that this is the config Hydra composes, for every experiment's sweep.
"""

from __future__ import annotations

import copy
from collections.abc import Hashable, Sequence

from hydra._internal.config_loader_impl import ConfigLoaderImpl, get_overrides_dirname
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override, OverrideType
from hydra.types import HydraContext
from omegaconf import DictConfig, OmegaConf, open_dict


class SweepComposer:
    """`compose(overrides)`: what `config_loader.load_sweep_config(base, overrides)` returns."""

    def __init__(self, context: HydraContext, base: DictConfig) -> None:
        self.loader, self.base = context.config_loader, base
        self.parser = OverridesParser.create()
        self.hydra_overrides = list(base.hydra.overrides.hydra)  # what load_sweep_config puts first
        self.composed: dict[Hashable, DictConfig] = {}

    def compose(self, overrides: Sequence[str]) -> DictConfig:
        parsed = self.parser.parse_overrides([*self.hydra_overrides, *overrides])
        plain = [self._is_plain_value(o) for o in parsed]
        key = tuple(
            o.key_or_group if p else ("as is", o.input_line) for o, p in zip(parsed, plain, strict=True)
        )
        values = [o for o, p in zip(parsed, plain, strict=True) if p]
        template = self.composed.get(key)  # equal keys (plain values left out): one defaults tree
        # A key taken for a plain value may be a group only a user's `hydra.searchpath` holds: the
        # composed tree records every group it chose from.
        if template is not None and not any(o.key_or_group in template.hydra.runtime.choices for o in values):
            return self._with_values(template, parsed, values)
        cfg = self.loader.load_sweep_config(self.base, list(overrides))
        self.composed.setdefault(key, copy.deepcopy(cfg))  # a copy: the caller sets the job's id on its own
        return cfg

    def _is_plain_value(self, override: Override) -> bool:
        """`key=value` of a scalar at a key that names no config group (nor Hydra's own)."""
        return (
            override.type == OverrideType.CHANGE
            and override.package is None
            and not override.is_hydra_override()
            and not override.is_sweep_override()
            and not isinstance(override.value(), dict | list)
            and not self.loader.repository.group_exists(override.key_or_group)
        )

    def _with_values(
        self, template: DictConfig, parsed: list[Override], values: list[Override]
    ) -> DictConfig:
        cfg = copy.deepcopy(template)
        ConfigLoaderImpl._apply_overrides_to_config(values, cfg)
        task = [o for o in parsed if not o.is_hydra_override()]
        dirname = cfg.hydra.job.config.override_dirname
        with open_dict(cfg.hydra):
            cfg.hydra.overrides.task = [o.input_line for o in task]
            cfg.hydra.job.override_dirname = get_overrides_dirname(
                overrides=task,
                kv_sep=dirname.kv_sep,
                item_sep=dirname.item_sep,
                exclude_keys=dirname.exclude_keys,
            )
        OmegaConf.copy_cache(from_config=self.base, to_config=cfg)
        return cfg
