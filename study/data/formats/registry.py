"""The dataset-format registry: a format is declared once, with its reader and what it can take.

A format the audit reads is a `DatasetFormat` passed to `register_format` in its own module: its
name (`dataset.format=<name>`), its reader, how a keep-list is applied to it (`drop_list`: a list of
episode indices to drop, with the format's own edit command if it has one; `filter_keys`: masks
written into the file; `none`: no tool edits it, scores.csv is the keep-list) and whether the file
holds named subsets that labels may come from. A format of a user's own is named by its import path,
`dataset.format=<module>:<attribute>`, which imports the module that registers it. `study.export`
writes only the formats that declare `writes`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from study.data.formats.episodes import Episodes
from study.registries import registered

Names = str | Sequence[str] | None
Reader = Callable[..., Episodes]  # (path, state, action, fps, **the format's own options)
KEEP_LISTS = ("drop_list", "filter_keys", "none")

_REGISTRY: dict[str, DatasetFormat] = {}


@dataclass(frozen=True)
class DatasetFormat:
    name: str
    read: Reader  # (path, state feature(s), action feature(s), fps or None, **options) -> Episodes
    keep_list: str  # drop_list | filter_keys | none
    masks: bool = False  # named subsets in the file: dataset.labels.source=filter_keys reads them
    writes: bool = False  # `study.export` writes pools in it (study.data.formats.pool)
    edit_command: Callable[[Path, str, Sequence[int]], str] | None = None  # the shell line that drops

    def __post_init__(self) -> None:
        if self.keep_list not in KEEP_LISTS:
            raise ValueError(
                f"format {self.name!r}: keep_list={self.keep_list!r}, allowed {' | '.join(KEEP_LISTS)}"
            )


def register_format(fmt: DatasetFormat) -> DatasetFormat:
    """Register `fmt` under its name (once; a second format of the same name is refused)."""
    if fmt.name in _REGISTRY and _REGISTRY[fmt.name] != fmt:
        raise ValueError(f"dataset format {fmt.name!r} is registered twice")
    _REGISTRY[fmt.name] = fmt
    return fmt


def registered_formats(writes: bool = False) -> tuple[str, ...]:
    """The names of the registered formats (only those `study.export` writes, if asked)."""
    return tuple(name for name, fmt in _REGISTRY.items() if fmt.writes or not writes)


def dataset_format(name: str) -> DatasetFormat:
    """The registered format `name`, or the one a `<module>:<attribute>` path names (imported)."""
    if name in _REGISTRY:
        return _REGISTRY[name]
    if ":" in name:
        return registered(
            name,
            "dataset.format",
            lambda f: isinstance(f, DatasetFormat) and _REGISTRY.get(f.name) is f,
            "make it a DatasetFormat passed to study.data.formats.register_format",
        )
    raise ValueError(
        f"dataset.format={name!r} is not a known format: allowed {' | '.join(_REGISTRY)}, "
        "or <module>:<attribute> for a format of your own"
    )
