"""Each reading's 14 detection entries on held-out seeds, composed exactly as its jobs are.

`python -m study.run reading=<name> regime=<r> metric=<m> seed=<s> stage=detect` would
give the same AUROC for each cell: the config, the pool and the metric are built by the
same code. Residuals are mean minus the paper's, with a 95% bootstrap CI over seeds.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from study.fit import compose
from study.fit.search import TOLERANCE, entries
from study.fit.tables import REGIMES
from study.metrics.detection import auroc
from study.pipeline.config import composed, hydra_session
from study.progress import progress
from study.report.reference import AUROC

N_BOOT, BOOT_SEED = 2000, 0


def reading_aurocs(
    readings: Sequence[str], seeds: Sequence[int], cache_dir: Path, overrides: Sequence[str] = ()
) -> pd.DataFrame:
    """One row per (reading, regime, metric, seed): the detection AUROC a detect job would report."""
    metrics = sorted({m for _, m in entries()})
    rows = []
    bar = progress(total=len(readings) * len(REGIMES) * len(seeds), desc="held-out seeds")
    with hydra_session():
        for reading in readings:
            configs = {m: composed([f"metric={m}", f"reading={reading}", *overrides]) for m in metrics}
            for regime in REGIMES:
                source = compose.PoolSource(
                    composed([f"regime={regime}", f"reading={reading}", *overrides]), cache_dir
                )
                for seed in seeds:
                    pool = source.pool(seed)
                    views, clean = pool.views(), compose.is_clean(pool)
                    for metric in AUROC[regime]:
                        score = compose.build(compose.metric_params(configs[metric], seed)).score(views)
                        rows.append(
                            {
                                "reading": reading,
                                "regime": regime,
                                "metric": metric,
                                "seed": seed,
                                "auroc": auroc(score, clean),
                            }
                        )
                    bar.update()
    bar.close()
    return pd.DataFrame(rows)


def residuals(aurocs: pd.DataFrame, tolerance: float = TOLERANCE) -> pd.DataFrame:
    """Per (reading, entry): held-out mean, the paper's mean, residual and its 95% CI, within tolerance."""
    rng = np.random.default_rng(BOOT_SEED)
    rows = []
    for (reading, regime, metric), part in aurocs.groupby(["reading", "regime", "metric"], sort=False):
        values = part["auroc"].to_numpy()
        paper = AUROC[regime][metric].mean
        boot = values[rng.integers(0, len(values), size=(N_BOOT, len(values)))].mean(axis=1) - paper
        residual = values.mean() - paper
        rows.append(
            {
                "reading": reading,
                "regime": regime,
                "metric": metric,
                "n_seeds": len(values),
                "mean": values.mean(),
                "sd": values.std(),
                "paper": paper,
                "residual": residual,
                "ci_low": np.quantile(boot, 0.025),
                "ci_high": np.quantile(boot, 0.975),
                "within": abs(residual) <= tolerance,
            }
        )
    return pd.DataFrame(rows)
