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
    success_rate: float  # the paper's protocol: share of scale.n_rollouts fresh episodes that succeed
    rollout_success: list[bool]
    n_train_demos: int
    n_rollouts: int
    n_kept: int
    pool_size: int
    keep_fraction: float
    train_defect_share: float
    kept_defect_share: float
    final_loss: float
    train_samples_per_second: float
    score_seconds: float
    train_seconds: float
    eval_seconds: float
    record_seconds: float
    total_seconds: float
    variant_values: dict[str, str] = field(default_factory=dict)  # the variant, one key per difference
    status: str = "ok"
    precision: str = "fp32"  # what policy.precision resolved to on this machine (auto: bf16 on AMX)
    train_group_size: int = 1  # policies trained in one stack with this one; train_seconds is its share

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
        """One flat row of the results table: scalars, AUROC per defect, and the variant's keys."""
        row = {k: v for k, v in asdict(self).items() if not isinstance(v, list | dict)}
        row |= {f"auroc_{defect}": value for defect, value in self.auroc_by_defect.items()}
        return row | self.variant_values
