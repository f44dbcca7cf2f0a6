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
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from study.audit.config import register
from study.audit.job import AuditSpec, load_dataset, run_audit
from study.data.formats import dataset_error
from study.metrics import DETECTORS, METRICS, Metric
from study.pipeline.config import PROJECT_ROOT, outputs_dir

log = logging.getLogger("study.audit")

register()


def build_metric(cfg: DictConfig, source: Path) -> Metric:
    """The configured metric; a metric that needs a sample rate gets the dataset's."""
    name = str(cfg.metric.name)
    if cfg.metric.get("_target_") is None:
        raise ValueError(
            f"metric={name} is not an audit metric (it reads hidden labels or curates nothing); "
            f"choose one of {', '.join(DETECTORS)}"
        )
    if getattr(METRICS.get(name), "needs_env", False):
        offline = [m for m, cls in METRICS.items() if not getattr(cls, "needs_env", False)]
        raise ValueError(
            f"metric={name} rolls policies out in the study's simulator, which a recorded dataset "
            f"does not have; choose one of {', '.join(offline)}"
        )
    if "rate_hz" in cfg.metric and cfg.dataset.fps is None:
        raise dataset_error(
            source,
            f"metric {name} needs the frame rate, which the dataset does not record",
            "give it as dataset.fps=<frames per second>",
        )
    return instantiate(cfg.metric, _convert_="all")


HYDRA_MADE = {"multirun.yaml"}  # what Hydra writes into a sweep folder before the first audit starts


def _remove_if_empty(folder: Path, outputs: Path) -> None:
    """Hydra creates the job folder (and its parents up to paths.outputs) before the audit starts:
    after a rejection, leave none of them behind unless they hold something else."""
    for path in [folder, *folder.parents]:
        if not path.is_dir() or not {p.name for p in path.iterdir()} <= HYDRA_MADE:
            return
        (path / "multirun.yaml").unlink(missing_ok=True)
        path.rmdir()
        if path == outputs:
            return


# An absolute config path: the audit runs from wherever the user's data is, not only the project root.
@hydra.main(version_base="1.3", config_path=str(PROJECT_ROOT / "conf"), config_name="audit")
def main(cfg: DictConfig) -> None:
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        if OmegaConf.is_missing(cfg.dataset, "path"):
            raise ValueError(
                "dataset.path is required: python -m study.audit dataset.format=... dataset.path=PATH"
            )
        dataset = OmegaConf.to_object(cfg.dataset)
        episodes = load_dataset(dataset)
        if cfg.dataset.fps is None and episodes.fps is not None:
            cfg.dataset.fps = dataset.fps = episodes.fps
        spec = AuditSpec(
            dataset=dataset,
            metric_name=str(cfg.metric.name),
            metric=build_metric(cfg, episodes.source),
            export=OmegaConf.to_object(cfg.export),
            rerun=OmegaConf.to_object(cfg.rerun),
            out_dir=out_dir,
            threads=int(cfg.threads),
            config_yaml=OmegaConf.to_yaml(cfg),
        )
        result = run_audit(spec, episodes)
    except (ValueError, InstantiationException) as err:
        _remove_if_empty(out_dir, outputs_dir(cfg))
        log.debug("audit rejected", exc_info=True)
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(1) from None
    report(result, out_dir)


def report(result: dict, out_dir: Path) -> None:
    """What a user needs on the console: the counts, the AUROC if labelled, where things are, the command."""
    data, exports = result["dataset"], result["exports"]
    log.info(
        "%s (%s) by %s: %d episodes, kept %d, dropped %d; results in %s",
        data["name"],
        data["format"],
        result["metric"],
        data["n_episodes"],
        result["n_kept"],
        result["n_dropped"],
        out_dir,
    )
    if result["detection"] is not None:
        d = result["detection"]
        log.info(
            "detection AUROC %.3f against %d labelled episodes (%s)", d["auroc"], d["n_labelled"], d["source"]
        )
    if exports.get("filter_key_file"):
        log.info("robomimic filter key %s written to %s", exports["filter_key"], exports["filter_key_file"])
    if "lerobot_command" in exports:
        if exports["lerobot_command"] is None:
            print("nothing to drop: every episode is kept")
        else:
            print("drop the other episodes with:")
            print(exports["lerobot_command"])


if __name__ == "__main__":
    main()
