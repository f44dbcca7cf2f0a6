"""The typed record a finished job writes as `result.json`, and its reader.

`result.json` is written last and atomically, so it exists only for a job that
finished; a file that does not parse as this record, or holds a value of the wrong
type (`"auroc": "abc"`, a missing key), is treated as unfinished.
"""

from __future__ import annotations

import json
import types
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Union, get_args, get_origin, get_type_hints

from study.atomic import write_text


class CorruptResult(ValueError):
    """A result.json that cannot be read as a `JobResult`."""


@dataclass
class JobResult:
    """One job's numbers: detection, curation, downstream success and timings."""

    regime: str
    metric: str
    seed: int
    scale: str
    variant: str  # what sets the job apart from the defaults ("" for none); see study.pipeline.variant
    config_hash: str
    auroc: float | None  # clean vs defective, clean = positive; None where there is nothing to detect
    auroc_by_defect: dict[str, float]
    n_train_demos: int  # the N demos sampled from the kept ones (trained on, unless stage is detect)
    n_kept: int
    pool_size: int
    keep_fraction: float
    train_defect_share: float
    kept_defect_share: float
    score_seconds: float
    total_seconds: float
    stage: str = "full"  # "detect": the job stopped after scoring, and every downstream field is None
    variant_values: dict[str, str] = field(default_factory=dict)  # the variant, one key per difference
    success_rate: float | None = None  # the paper's protocol: share of n_rollouts fresh episodes that succeed
    rollout_success: list[bool] = field(default_factory=list)
    n_rollouts: int = 0
    final_loss: float | None = None
    train_samples_per_second: float | None = None
    train_seconds: float = 0.0
    eval_seconds: float = 0.0
    record_seconds: float = 0.0
    # The large evaluation: scale.n_eval episodes of the same evaluation stream (its first
    # n_rollouts are the protocol's), for a precise success rate and how the failures end.
    success_rate_large: float | None = None  # share of the n_eval_large episodes that succeed
    n_eval_large: int = 0
    failure_modes: dict[str, float] = field(default_factory=dict)  # share of them per failure mode
    selected_step: int | None = None  # training step whose weights are the policy (held-out choice)
    status: str = "ok"
    precision: str | None = None  # what policy.precision resolved to on this machine (auto: measured)
    train_group_size: int = 0  # policies trained in one stack with this one (0: detect, none trained)
    reading: str = "ours"  # the conf/reading option its metric, injector and simulator choices come from
    # The mechanism (study.evaluate.signature), on the large evaluation: the share of its episodes that
    # commanded the gripper open while carrying the block away from the goal, and the mean gripper
    # command while carrying, over the whole carry and over the early-release band of it (None where
    # no episode carried there, and for a detect job).
    release_signature_share: float | None = None
    carry_gripper_command: float | None = None
    release_region_command: float | None = None
    # Episode length (study.pipeline.detection): the AUROC within length strata, the Spearman of score
    # with length and its severity (none|mild|moderate|severe), the window a truncating metric saw, the
    # share of defective demos changed inside it and the AUROC bound that share allows; None where
    # undefined, with the reason in length_notes.
    auroc_length_matched: float | None = None
    length_spearman: float | None = None
    length_confound: str | None = None
    truncate_t: int | None = None
    defects_in_window: float | None = None
    honest_ceiling: float | None = None
    length_notes: dict[str, str] = field(default_factory=dict)

    def save(self, path: Path) -> None:
        write_text(path, json.dumps(asdict(self), indent=2))

    @classmethod
    def load(cls, path: Path) -> JobResult:
        """Read `path`; raise `CorruptResult` naming the file if it is not a complete record."""
        try:
            data = json.loads(Path(path).read_text())
            known = {f.name for f in fields(cls)}
            values = {k: v for k, v in data.items() if k in known}
            hints = get_type_hints(cls)
            wrong = [
                f"{k}={v!r} is not {_describe(hints[k])}" for k, v in values.items() if not _is(v, hints[k])
            ]
            if wrong:  # a record of the wrong types would be skipped as done and break the results table
                raise TypeError("; ".join(wrong))
            return cls(**values)
        except (ValueError, TypeError, AttributeError) as err:
            raise CorruptResult(f"{path} is not a readable result record ({err}); rerun its job") from err

    def row(self) -> dict[str, Any]:
        """One flat row of the results table: scalars, AUROC per defect, failure-mode shares
        (`failure_<mode>`), and the variant's keys."""
        row = {k: v for k, v in asdict(self).items() if not isinstance(v, list | dict)}
        row |= {f"auroc_{defect}": value for defect, value in self.auroc_by_defect.items()}
        row |= {f"failure_{mode}": share for mode, share in self.failure_modes.items()}
        return row | self.variant_values


def _is(value: Any, hint: Any) -> bool:
    """True if a JSON value is of the field type `hint` (an int passes for a float, a bool for neither)."""
    origin, args = get_origin(hint), get_args(hint)
    if origin in (Union, types.UnionType):
        return any(_is(value, arg) for arg in args)
    if origin is list:
        return isinstance(value, list) and all(_is(v, args[0]) for v in value)
    if origin is dict:
        return isinstance(value, dict) and all(_is(k, args[0]) and _is(v, args[1]) for k, v in value.items())
    if hint is type(None):
        return value is None
    if hint is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, hint)


def _describe(hint: Any) -> str:
    return hint.__name__ if isinstance(hint, type) and get_origin(hint) is None else str(hint)
