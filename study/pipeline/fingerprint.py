"""A job's fingerprint: the hash of every config value and source file behind its numbers (what a
resume compares), and the re-check just before the job commits its result that they still hold.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from omegaconf import DictConfig, OmegaConf

from study.learn.precision import resolve_precision
from study.pipeline import layout, lock
from study.pipeline import parent as sweep_parent
from study.pipeline.job import JobSpec
from study.pipeline.variant import ignored
from study.provenance import code_digest, config_hash, target_modules

# The code a job's numbers come from is the import closure of `run_job`, less the Rerun side channel,
# and that of every class or function its config builds from a `_target_` (a metric, its helpers).
JOB_CODE = "study.pipeline.job"
SIDE_CHANNELS = ("study.recording", "study.progress", "study.atomic")


def job_code(values: Mapping[str, Any], fresh: bool = False) -> dict[str, str]:
    """Code digest per module root a job runs: `JOB_CODE` and each `_target_`'s module.

    `fresh`: read the source files again, past the per-process cache (and without refilling it:
    the jobs this process runs next still run the code it imported)."""
    digest = code_digest.__wrapped__ if fresh else code_digest
    roots = dict.fromkeys([JOB_CODE, *target_modules(values)])
    return {root: digest(root, SIDE_CHANNELS) for root in roots}


def job_hash(cfg: DictConfig, fresh: bool = False) -> str:
    """Hash of every config value and source file that can change a job's numbers.

    `policy.precision: auto` counts as what it resolves to on this CPU: a bf16 result made
    where bf16 is fast is not a finished fp32 job on a CPU where auto chose fp32."""
    values = OmegaConf.to_container(cfg, resolve=True)
    for key in ("paths", "rerun", "threads", *ignored(cfg)):  # and what the job reads nothing of
        values.pop(key, None)
    policy = values.get("policy")
    if isinstance(policy, dict) and "precision" in policy:
        policy["precision"] = resolve_precision(str(policy["precision"]))
    return config_hash({"config": values, "code": job_code(values, fresh)})


class CodeChanged(RuntimeError):
    """The study's source changed on disk while a job ran: its numbers are of neither version."""


def check_commit(cfg: DictConfig, spec: JobSpec) -> None:
    """Just before a job commits result.json: it still holds its folder's lock, and the code on disk is
    the code it started with (a result filed under a hash its code does not have would be skipped as
    done by every later resume)."""
    if not lock.held(spec.out_dir):
        raise RuntimeError(f"{spec.out_dir}: this process no longer holds {layout.LOCK}; result not written")
    if sweep_parent.gone():  # the watchdog polls; this closes the gap between its polls
        raise RuntimeError("the sweep that launched this worker is gone; result not written")
    if job_hash(cfg, fresh=True) != spec.config_hash:
        raise CodeChanged(
            f"the study's code changed on disk while this job ran (config hash {spec.config_hash} at its "
            "start); its result is not committed: run the same command again to redo it on the new code"
        )
