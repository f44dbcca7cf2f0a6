"""Hydra entry point: `python -m study.audit [-m] dataset.format=... dataset.path=... metric=...`.

The only audit module that knows about Hydra: it turns the composed config
into a typed `AuditSpec`, fills in the dataset's frame rate for metrics that
need one, and turns a rejected dataset into one clear message, exit status 1
and an output folder that does not exist.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import InstantiationException
from hydra.types import RunMode
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from study.audit.config import ALL, OFFLINE_METRICS, AuditConfig, register
from study.audit.job import AuditSpec, load_dataset, run_audit
from study.audit.sweep import OK
from study.cli import one_line_errors, typo_hints
from study.data.formats import dataset_error
from study.metrics import METRICS, Metric
from study.pipeline.config import CONF, outputs_dir

log = logging.getLogger("study.audit")

register()


def audit_metric(cfg: DictConfig, source: Path) -> Metric:
    """The configured metric; a metric that needs a sample rate gets the dataset's."""
    name = str(cfg.metric.name)
    if cfg.metric.get("_target_") is None:
        raise ValueError(
            f"metric={name} is not an audit metric (it reads hidden labels or curates nothing); "
            f"choose one of {', '.join(OFFLINE_METRICS)}, or metric={ALL} for all of them"
        )
    if getattr(METRICS.get(name), "needs_env", False):
        raise ValueError(
            f"metric={name} rolls policies out in the study's simulator, which a recorded dataset "
            f"does not have; choose one of {', '.join(OFFLINE_METRICS)}, or metric={ALL}"
        )
    if "rate_hz" in cfg.metric and cfg.dataset.fps is None:
        raise dataset_error(
            source,
            f"metric {name} needs the frame rate, which the dataset does not record",
            "give it as dataset.fps=<frames per second>",
        )
    return instantiate(cfg.metric, _convert_="all")


def build_members(cfg: DictConfig, source: Path) -> dict[str, Metric]:
    """metric=all: every offline metric, each built from its own config under metric.members; a member set
    to null is left out (the JIGSAWS sweep's gripper timing, which its gripper angles do not fit)."""
    members = {n: m for n, m in (cfg.metric.get("members") or {}).items() if m is not None}
    need_rate = [n for n, m in members.items() if "rate_hz" in m]
    if need_rate and cfg.dataset.fps is None:
        raise dataset_error(
            source,
            f"metric=all runs {', '.join(need_rate)}, which need the frame rate the dataset does not record",
            "give it as dataset.fps=<frames per second>",
        )
    return {str(n): instantiate(m, _convert_="all") for n, m in members.items()}


HYDRA_MADE = {"multirun.yaml"}  # what Hydra writes into a sweep folder before the first audit starts


def _remove_if_empty(folder: Path, outputs: Path, keep: set[str] = HYDRA_MADE) -> None:
    """Hydra creates the job folder (and its parents up to paths.outputs) before the audit starts:
    after a rejection, leave none of them behind unless they hold something else.

    In a sweep multirun.yaml stays until the sweep ends (`study.audit.sweep` decides).
    """
    for path in [folder, *folder.parents]:
        if not path.is_dir() or not {p.name for p in path.iterdir()} <= HYDRA_MADE:
            return
        if (path / "multirun.yaml").exists() and "multirun.yaml" in keep:
            return
        (path / "multirun.yaml").unlink(missing_ok=True)
        path.rmdir()
        if path == outputs:
            return


def audit(cfg: DictConfig, out_dir: Path) -> dict:
    """Read the dataset, build the metric(s) and run the audit; a rejected input raises ValueError."""
    if OmegaConf.is_missing(cfg.dataset, "path"):
        raise ValueError(
            "dataset.path is required: python -m study.audit dataset.format=... dataset.path=PATH"
        )
    dataset = OmegaConf.to_object(cfg.dataset)
    episodes = load_dataset(dataset)
    if cfg.dataset.fps is None and episodes.fps is not None:
        cfg.dataset.fps = dataset.fps = episodes.fps
    every = str(cfg.metric.name) == ALL
    spec = AuditSpec(
        dataset=dataset,
        metric_name=str(cfg.metric.name),
        metric=None if every else audit_metric(cfg, episodes.source),
        members=build_members(cfg, episodes.source) if every else {},
        export=OmegaConf.to_object(cfg.export),
        rerun=OmegaConf.to_object(cfg.rerun),
        out_dir=out_dir,
        threads=int(cfg.threads),
        config_yaml=OmegaConf.to_yaml(cfg),
        detection=OmegaConf.to_object(cfg.detection),
    )
    return run_audit(spec, episodes)


# An absolute config path: the audit runs from wherever the user's data is, not only the project root.
@typo_hints("study.audit", AuditConfig)
@hydra.main(version_base="1.3", config_path=str(CONF), config_name="audit")
@one_line_errors("study.audit")
def main(cfg: DictConfig) -> str:
    """One audit. In a sweep a failed audit is reported and the sweep goes on (exit 1 at its end)."""
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    sweep = HydraConfig.get().mode == RunMode.MULTIRUN
    try:
        result = audit(cfg, out_dir)
    except (ValueError, InstantiationException) as err:
        _remove_if_empty(out_dir, outputs_dir(cfg), HYDRA_MADE if sweep else set())
        log.debug("audit rejected", exc_info=True)
        print(f"error: {f'metric={cfg.metric.name}: ' if sweep else ''}{err}", file=sys.stderr)
        if sweep:
            return "failed"
        raise SystemExit(1) from None
    except BaseException:  # a bug: its traceback, but no empty folders left behind
        _remove_if_empty(out_dir, outputs_dir(cfg), HYDRA_MADE if sweep else set())
        raise
    report(result, out_dir)
    if cfg.report == "on":
        from study.audit.page import write_report  # the kernel's machinery: loaded only when asked

        log.info("report: %s", write_report(out_dir))
    return OK


def report(result: dict, out_dir: Path) -> None:
    """The console: what was read, the counts, the AUROC, where the results are, the command."""
    data, exports = result["dataset"], result["exports"]
    log.info(
        "%s (%s): %d episodes; state %s (%d columns), action %s (%d columns); results in %s",
        data["name"],
        data["format"],
        data["n_episodes"],
        " + ".join(data["state"]),
        len(data["state_columns"]),
        " + ".join(data["action"]),
        len(data["action_columns"]),
        out_dir,
    )
    per_metric = result.get("per_metric") or {result["metric"]: result}
    for name, r in per_metric.items():
        log.info("%s: kept %d, dropped %d", name, r["n_kept"], r["n_dropped"])
        if r["detection"] is not None:
            d = r["detection"]
            log.info("  detection AUROC %.3f against %d labelled episodes", d["auroc"], d["n_labelled"])
        _report_length(name, r, result.get("truncate_t"))
    if "rank_correlation" in result:
        log.info("rank correlations between the metrics:\n%s", _correlation_text(result["rank_correlation"]))
        log.info("episodes every metric drops: %s", ", ".join(result["dropped_by_every_metric"]) or "none")
    if exports.get("filter_key_file"):
        keys = exports.get("filter_keys") or {
            result["metric"]: [exports["filter_key"], *exports["split_keys"]]
        }
        log.info(
            "robomimic filter keys %s written to %s",
            ", ".join(k for ks in keys.values() for k in ks),
            exports["filter_key_file"],
        )
    fmt = result["dataset"]["format"]
    if "drop_list" in exports:
        command = exports.get(f"{fmt}_command")
        if not result["n_dropped"]:
            print("nothing to drop: every episode is kept")
        elif command is None:
            print(f"the episode indices to drop are listed in {exports['drop_list']}")
        else:
            print(
                "drop the other episodes with (lerobot >= 0.5.0):" if fmt == "lerobot" else "drop them with:"
            )
            print(command)


def _report_length(name: str, r: dict, truncate_t: int | None) -> None:
    """Each metric's Spearman with episode length and its severity; a severe one is a warning."""
    if r["length_spearman"] is None:
        log.info("  length: %s", r["length_note"])
        return
    log.info("  length: Spearman r %.2f with episode length (%s)", r["length_spearman"], r["length_confound"])
    if r["length_confound"] == "severe" and name != "length":
        fix = (
            "score the first steps only: detection.length_control=truncate detection.truncate_t=<the "
            "shortest good episode's length>"
            if truncate_t is None
            else f"it persists within the first {truncate_t} steps: compare with metric=length"
        )
        log.warning("%s ranks episodes almost as their length does (|r| >= 0.7): %s", name, fix)


def _rho(value: float | None) -> str:
    return f" {'—':>8}" if value is None else f" {value:8.2f}"


def _correlation_text(table: dict[str, dict[str, float | None]]) -> str:
    names = list(table)
    width = max(len(n) for n in names)
    lines = [" " * width + "".join(f" {n[:8]:>8}" for n in names)]
    lines += [f"{a:<{width}}" + "".join(_rho(table[a][b]) for b in names) for a in names]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
