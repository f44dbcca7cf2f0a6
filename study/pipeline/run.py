"""Hydra entry point: `python -m study.run [-m] key=value ...`.

The only module that knows about Hydra: it turns the composed config into a
typed `JobSpec`, skips a job that already finished under the same config,
and records a failure (traceback in the job folder) instead of losing it.
"""

from __future__ import annotations

import json
import logging
import shutil
import time
import traceback
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from study.atomic import write_text
from study.pipeline.config import outputs_dir, register
from study.pipeline.job import JobSpec, finished, run_job
from study.pipeline.layout import FAILURE, RESULT, TRACEBACK
from study.provenance import code_digest, config_hash

log = logging.getLogger("study")
HYDRA_MADE = {".hydra", "run.log"}  # what Hydra writes into a job folder before our code runs

register()


# The code a job's numbers come from is the import closure of `run_job`, less the Rerun side channel.
JOB_CODE = "study.pipeline.job"
SIDE_CHANNELS = ("study.recording", "study.progress", "study.atomic")


def job_hash(cfg: DictConfig) -> str:
    """Hash of every config value and source file that can change a job's numbers."""
    values = OmegaConf.to_container(cfg, resolve=True)
    for key in ("paths", "rerun", "threads"):
        values.pop(key, None)
    return config_hash({"config": values, "code": code_digest(JOB_CODE, SIDE_CHANNELS)})


def build_spec(cfg: DictConfig, out_dir: Path) -> JobSpec:
    """Typed values for the job; every range check runs here, before any work."""
    typed = OmegaConf.to_object(cfg)
    metric_cfg = cfg.metric
    metric = None if metric_cfg.get("_target_") is None else instantiate(metric_cfg, _convert_="all")
    return JobSpec(
        regime=typed.regime,
        metric_name=str(metric_cfg.name),
        metric=metric,
        seed=typed.seed,
        sim=typed.sim,
        defects=typed.defects,
        policy=typed.policy,
        scale=typed.scale,
        curation=typed.curation,
        rerun=typed.rerun,
        out_dir=out_dir,
        cache_dir=outputs_dir(cfg) / "cache" / "datasets",
        config_hash=job_hash(cfg),
        threads=typed.threads,
    )


def _summary(result: dict[str, Any]) -> str:
    auroc = "  n/a" if result["auroc"] is None else f"{result['auroc']:.3f}"
    return (
        f"{result['regime']}/{result['metric']}/seed={result['seed']}: AUROC {auroc}  "
        f"success {result['success_rate']:.2f}  {result['total_seconds']:.1f} s"
    )


def _discard_if_empty(out_dir: Path) -> None:
    """Remove a job folder that holds nothing but what Hydra put there."""
    if out_dir.is_dir() and {p.name for p in out_dir.iterdir()} <= HYDRA_MADE:
        shutil.rmtree(out_dir, ignore_errors=True)


def _record_failure(out_dir: Path, cfg: DictConfig, err: BaseException) -> None:
    (out_dir / RESULT).unlink(missing_ok=True)
    write_text(out_dir / TRACEBACK, traceback.format_exc())
    failure = {
        "regime": cfg.regime.name,
        "metric": cfg.metric.name,
        "seed": cfg.seed,
        "status": "failed",
        "error": f"{type(err).__name__}: {err}",
        "time": time.time(),
    }
    write_text(out_dir / FAILURE, json.dumps(failure, indent=2))


@hydra.main(version_base="1.3", config_path="../../conf", config_name="config")
def main(cfg: DictConfig) -> str:
    """Run one job. In a multirun a failure is recorded and the sweep goes on
    (the aggregate callback then exits non-zero); a single run re-raises."""
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    multirun = HydraConfig.get().mode == RunMode.MULTIRUN
    name = f"{cfg.regime.name}/{cfg.metric.name}/seed={cfg.seed}"
    started = False
    try:
        spec = build_spec(cfg, out_dir)
        started = True
        if finished(out_dir, spec.config_hash):
            log.info("%s: already finished with this config, skipped (%s)", name, out_dir / RESULT)
            return "skipped"
        (out_dir / RESULT).unlink(missing_ok=True)  # a result of another config is stale
        result = run_job(spec)
    except Exception as err:
        if not multirun and not started:
            _discard_if_empty(out_dir)  # rejected before any work: leave nothing behind
        if out_dir.is_dir():
            _record_failure(out_dir, cfg, err)
        log.error("%s: FAILED: %s", name, err)
        if not multirun:
            raise
        return "failed"
    (out_dir / FAILURE).unlink(missing_ok=True)
    log.info(_summary(result))
    return "ok"


if __name__ == "__main__":
    main()
