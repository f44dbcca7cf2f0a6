"""Wall-clock cost of auditing a large dataset: read, score with every detector, write every output.

A simulated pool of n episodes is written in both formats; then, per format,
each of the seven detectors audits it as `python -m study.audit -m
metric=<all seven>` does: one process, the file read by the first audit and
reused by the others (files unchanged), each audit writing scores.csv, the
keep-list, its export (robomimic: the default, a copy of the file with the
filter key added, deleted after timing to spare the disk) and the recording;
then report.html of the first audit, timed apart (`report_seconds`).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import pandas as pd

from study.audit.config import DatasetConfig, ExportConfig
from study.audit.job import AuditSpec, load_dataset, run_audit
from study.audit.page import write_report
from study.data.defects import DefectParams, make_dataset
from study.data.formats import FORMATS
from study.data.formats.lerobot_write import FileLayout
from study.data.formats.pool import export_pool
from study.metrics import PAPER_DETECTORS, metric_named
from study.pipeline.config import composed_regime, composed_testbed
from study.pipeline.layout import CURATED
from study.recording import RerunConfig


def _metric(name: str, fps: float):
    fields = {f.name for f in dataclasses.fields(metric_named(name))}
    return metric_named(name, **({"rate_hz": fps} if "rate_hz" in fields else {}))


def bench(
    workdir: Path, n_episodes: int = 10_000, seed: int = 0, report: bool = True
) -> tuple[pd.DataFrame, dict[str, float]]:
    """Rows (format, metric, seconds, read_seconds) and the one-off costs (simulating, writing the files,
    and with `report` the report.html of the first format's first audit, as report=on writes it)."""
    testbed = composed_testbed()
    t0 = time.perf_counter()
    pool = make_dataset(composed_regime("subtle"), DefectParams(), testbed, n_episodes, seed)
    costs = {"simulate_seconds": time.perf_counter() - t0}
    t0 = time.perf_counter()
    paths = export_pool(pool, workdir / "data", "bench", testbed, FORMATS, FileLayout())
    costs["export_seconds"] = time.perf_counter() - t0
    del pool
    rows = []
    for fmt in FORMATS:
        cfg = DatasetConfig(format=fmt, path=str(paths[fmt]), fps=1.0 / testbed.dt)
        for name in PAPER_DETECTORS:
            t0 = time.perf_counter()
            episodes = load_dataset(cfg)
            read = time.perf_counter() - t0
            spec = AuditSpec(
                dataset=cfg,
                metric_name=name,
                metric=_metric(name, cfg.fps),
                export=ExportConfig(robomimic="copy", filter_key=f"audit_{name}"),
                rerun=RerunConfig(),
                out_dir=workdir / "audit" / fmt / name,
            )
            run_audit(spec, episodes)
            rows.append(
                {"format": fmt, "metric": name, "seconds": time.perf_counter() - t0, "read_seconds": read}
            )
            (spec.out_dir / CURATED).unlink(missing_ok=True)
            if report and "report_seconds" not in costs:
                t0 = time.perf_counter()
                write_report(spec.out_dir)
                costs["report_seconds"] = time.perf_counter() - t0
    return pd.DataFrame(rows), costs
