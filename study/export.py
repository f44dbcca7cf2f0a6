"""`python -m study.export [key=value ...]`: a study pool as LeRobot v3.0 and robomimic datasets.

Writes into outputs/export/<regime>-seed<seed>-n<pool>[-<variant>]/ (the variant, as a job folder's,
lists the pool's physics and defects unlike the defaults', e.g. `-sim=compliant`; the default pool has
none, so its folder is never overwritten by another pool's): `<pool>_lerobot/`
(a v3.0 dataset folder), `<pool>_robomimic.hdf5` (labels also as filter keys
clean, defective and one per injector) and `labels.csv` (episode_id,
study_id, label). Auditing either file with `python -m study.audit` gives the
scores the study computes for the same pool, metric and seed.
"""

from __future__ import annotations

import logging
import sys
from dataclasses import dataclass, field
from pathlib import Path

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from study.checks import require, require_int
from study.cli import one_line_errors, typo_hints
from study.data.defects import make_dataset
from study.data.formats import FORMATS
from study.data.formats.lerobot_write import FileLayout
from study.data.formats.pool import export_pool
from study.pipeline.config import CONF, MAX_SEED, StudyConfig, outputs_dir, register
from study.pipeline.layout import pool_name
from study.testbed import make_testbed

log = logging.getLogger("study.export")


@dataclass
class PoolExportConfig:
    formats: list[str] = field(default_factory=lambda: list(FORMATS))
    episodes_per_file: int = 100
    chunks_size: int = 1000

    def __post_init__(self) -> None:
        allowed = f"a non-empty list of {' | '.join(FORMATS)}"
        require(
            bool(self.formats) and set(self.formats) <= set(FORMATS), "export.formats", self.formats, allowed
        )
        require_int("export.episodes_per_file", self.episodes_per_file, 1)
        require_int("export.chunks_size", self.chunks_size, 1)


@dataclass
class ExportAppConfig(StudyConfig):
    export: PoolExportConfig = field(default_factory=PoolExportConfig)


register()
ConfigStore.instance().store(name="export_schema", node=ExportAppConfig)


@typo_hints("study.export", ExportAppConfig)
@hydra.main(version_base="1.3", config_path=str(CONF), config_name="export")
@one_line_errors("study.export")
def main(cfg: DictConfig) -> None:
    """Export the pool; a rejected config is one message, exit status 1, and no output folder."""
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        export(cfg, out_dir)
    except (ValueError, OmegaConfBaseException) as err:
        _remove_if_empty(out_dir, outputs_dir(cfg))
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(1) from None


def _remove_if_empty(folder: Path, outputs: Path) -> None:
    """Hydra makes the run folder before the export starts: a rejected export removes what is left empty."""
    for path in [folder, *folder.parents]:
        if not path.is_dir() or any(path.iterdir()):
            return
        path.rmdir()
        if path == outputs:
            return


def export(cfg: DictConfig, out_dir: Path) -> None:
    require_int("seed", cfg.seed, 0, MAX_SEED)  # numpy's own text would not name the key
    regime, sim, defects = (OmegaConf.to_object(cfg[k]) for k in ("regime", "sim", "defects"))
    scale, export = OmegaConf.to_object(cfg.scale), OmegaConf.to_object(cfg.export)
    testbed_config = OmegaConf.to_object(cfg.testbed)
    testbed = make_testbed(testbed_config, sim, OmegaConf.to_object(cfg.task))
    if testbed.pool_files() is None:
        raise ValueError(f"testbed={testbed.name}: its pools cannot be exported; export testbed=numpy pools")
    dataset = make_dataset(regime, defects, testbed, scale.pool_size, int(cfg.seed), testbed_config.end)
    layout = FileLayout(episodes_per_file=export.episodes_per_file, chunks_size=export.chunks_size)
    name = pool_name(regime.name, int(cfg.seed), scale.pool_size)
    written = export_pool(dataset, out_dir, name, testbed, tuple(export.formats), layout)
    for kind, path in written.items():
        log.info("%s: %s", kind, path)


if __name__ == "__main__":
    main()
