"""The typed record a finished job writes as `result.json`, and its reader.

`result.json` is written last and atomically, so it exists only for a job that
finished; a file that does not parse as this record is treated as unfinished.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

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
    precision: str | None = None  # what policy.precision resolved to on this machine (auto: bf16 on AMX)
    train_group_size: int = 0  # policies trained in one stack with this one (0: detect, none trained)
    reading: str = "ours"  # the conf/reading option its metric, injector and simulator choices come from

    def save(self, path: Path) -> None:
        write_text(path, json.dumps(asdict(self), indent=2))

    @classmethod
    def load(cls, path: Path) -> JobResult:
        """Read `path`; raise `CorruptResult` naming the file if it is not a complete record."""
        try:
            data = json.loads(Path(path).read_text())
            known = {f.name for f in fields(cls)}
            return cls(**{k: v for k, v in data.items() if k in known})
        except (ValueError, TypeError, AttributeError) as err:
            raise CorruptResult(f"{path} is not a readable result record ({err}); rerun its job") from err

    def row(self) -> dict[str, Any]:
        """One flat row of the results table: scalars, AUROC per defect, failure-mode shares
        (`failure_<mode>`), and the variant's keys."""
        row = {k: v for k, v in asdict(self).items() if not isinstance(v, list | dict)}
        row |= {f"auroc_{defect}": value for defect, value in self.auroc_by_defect.items()}
        row |= {f"failure_{mode}": share for mode, share in self.failure_modes.items()}
        return row | self.variant_values
