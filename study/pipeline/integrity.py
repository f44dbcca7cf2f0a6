"""Whether a job folder holds a whole result of its own job: what "done" means to a resume and a table.

A result.json that parses (`JobResult.load`) can still be no result: a value out of range (an AUROC
of 1.7, a negative count, a NaN time), a record copied from another job's folder, a scores.csv cut
short or missing, an unreadable config.yaml. Each of these is named, with its folder, and the job is
redone on resume and left out of the table, as a job that never finished.

Not imported by `study.pipeline.job`: these checks read a job's outputs, they do not shape its
numbers, so changing them never changes a job's code hash.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import yaml

from study.pipeline import layout
from study.pipeline.result import CorruptResult, JobResult

COUNTS = ("seed", "n_train_demos", "n_kept", "pool_size", "n_rollouts", "n_eval_large", "train_group_size")
SECONDS = ("score_seconds", "total_seconds", "train_seconds", "eval_seconds", "record_seconds")
UNIT = ("auroc", "auroc_length_matched", "honest_ceiling", "success_rate", "success_rate_large")  # or None
STAGES = ("full", "detect")
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # the C loader: a table reads hundreds of configs


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


def _in_unit(value: Any) -> bool:
    return _finite(value) and 0 <= value <= 1


def _share(name: str, value: float, of: int) -> list[str]:
    """A share over `of` items lies in [0, 1]; NaN only where there was nothing to share (of == 0)."""
    if of == 0 and isinstance(value, float) and math.isnan(value):
        return []
    return [] if _in_unit(value) else [f"{name}={value!r} is not a share in [0, 1]"]


def value_problems(result: JobResult) -> list[str]:
    """What in a parsed record is out of range: each a `key=value` and what it must be."""
    problems = [f"{k}={getattr(result, k)!r} is not a count >= 0" for k in COUNTS if getattr(result, k) < 0]
    problems += [
        f"{k}={getattr(result, k)!r} is not a finite time >= 0"
        for k in SECONDS
        if not (_finite(getattr(result, k)) and getattr(result, k) >= 0)
    ]
    problems += [
        f"{k}={getattr(result, k)!r} is neither null nor in [0, 1]"
        for k in UNIT
        if getattr(result, k) is not None and not _in_unit(getattr(result, k))
    ]
    for group in ("auroc_by_defect", "failure_modes"):
        values: dict[str, float] = getattr(result, group)
        problems += [f"{group}.{k}={v!r} is not in [0, 1]" for k, v in values.items() if not _in_unit(v)]
    problems += _share("train_defect_share", result.train_defect_share, result.n_train_demos)
    problems += _share("kept_defect_share", result.kept_defect_share, result.n_kept)
    if not (_finite(result.keep_fraction) and 0 < result.keep_fraction <= 1):
        problems.append(f"keep_fraction={result.keep_fraction!r} is not in (0, 1]")
    if not result.n_train_demos <= result.n_kept <= result.pool_size:
        problems.append(
            f"n_train_demos={result.n_train_demos} <= n_kept={result.n_kept} <= pool_size="
            f"{result.pool_size} does not hold"
        )
    if result.stage not in STAGES:
        problems.append(f"stage={result.stage!r} is not one of {', '.join(STAGES)}")
    elif result.stage == "full" and result.success_rate is None:
        problems.append("stage='full' but success_rate is null: the job never evaluated its policy")
    if result.status != "ok":
        problems.append(f"status={result.status!r}, not 'ok'")
    return problems


def identity_problems(folder: Path, result: JobResult) -> list[str]:
    """The record must be of the job whose folder holds it (`layout.job_dir` of its own names)."""
    names = (result.scale, result.regime, result.metric, result.seed, result.variant)
    own = layout.job_dir(Path(), *names)  # runs/<scale>/.../seed=<seed>, relative
    if Path(folder).parts[-len(own.parts) :] == own.parts:
        return []
    return [
        f"it records the job {own.as_posix()} (scale/regime/metric/[variant/]seed), "
        "not this folder's: a result copied or moved from another job"
    ]


def scores_problems(folder: Path, pool_size: int) -> list[str]:
    """scores.csv holds one row per pool demo, each demo once."""
    path = Path(folder) / layout.SCORES
    try:
        with path.open(newline="") as handle:
            ids = [row.get("demo_id") for row in csv.DictReader(handle)]
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        return [f"{layout.SCORES} is missing or unreadable ({err})"]
    if None in ids or len(set(ids)) != len(ids) or len(ids) != pool_size:
        return [f"{layout.SCORES} has {len(ids)} rows of {len(set(ids))} distinct demo ids, not {pool_size}"]
    return []


def config_problems(folder: Path, result: JobResult) -> list[str]:
    """config.yaml parses, and names the job the record names."""
    path = Path(folder) / layout.CONFIG
    try:
        config = yaml.load(path.read_text(), Loader=_Loader)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        return [f"{layout.CONFIG} is missing or unreadable ({type(err).__name__}: {err})"]
    if not isinstance(config, dict):
        return [f"{layout.CONFIG} is not a mapping of config keys"]
    names = {"regime": result.regime, "metric": result.metric, "scale": result.scale}
    names["reading"] = result.reading
    found = {k: (config.get(k) or {}).get("name") if isinstance(config.get(k), dict) else None for k in names}
    wrong = [f"{k}.name={found[k]!r}" for k in names if found[k] != names[k]]
    wrong += [] if config.get("seed") == result.seed else [f"seed={config.get('seed')!r}"]
    testbed = result.variant_values.get("testbed")
    if testbed is not None and (config.get("testbed") or {}).get("name") != testbed:
        wrong.append(f"testbed.name={(config.get('testbed') or {}).get('name')!r}")
    if wrong:
        return [f"{layout.CONFIG} is of another job than result.json ({', '.join(wrong)})"]
    return []


def job_problems(folder: Path, result: JobResult) -> list[str]:
    """Everything that keeps a parsed record in `folder` from being that job's whole result."""
    return (
        value_problems(result)
        + identity_problems(folder, result)
        + scores_problems(folder, result.pool_size)
        + config_problems(folder, result)
    )


def whole_result(folder: Path) -> JobResult:
    """`folder`'s result, if it is whole and its own; else `CorruptResult` naming the folder and why."""
    result = JobResult.load(Path(folder) / layout.RESULT)
    problems = job_problems(folder, result)
    if problems:
        listed = "; ".join(problems)
        raise CorruptResult(f"{folder} is not a whole result of its job: {listed}; rerun its job")
    return result


def unfinished_reason(folder: Path, config_hash: str) -> str | None:
    """None if `folder` holds a whole result of the config hashed `config_hash`, else why not."""
    if not (Path(folder) / layout.RESULT).exists():
        return f"no {layout.RESULT}"
    try:
        result = whole_result(folder)
    except (OSError, CorruptResult) as err:
        return str(err)
    if result.config_hash != config_hash:
        return "a result of another config or code"
    return None
