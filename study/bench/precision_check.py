"""Does bf16 training move clean success? The same jobs in fp32 and bf16, paired by seed.

    python -m study.bench.precision_check [--seeds 20] [--episodes 500] [--outputs outputs/precision]
                                          [--policy diffusion]

Runs `metric=oracle` (the curation that keeps clean demos only, N=150 of them) for
seeds 0..S-1 with `policy.precision=fp32,bf16` through the real CLI, under the default learner or
the `conf/policy` option `--policy` names, reads the
large evaluation set (`success_rate_large`, `scale.n_eval` episodes), then compares: each precision's mean
success over seeds with its 95% bootstrap CI, and the paired bf16 - fp32
difference with its CI. bf16 passes if its mean lies inside fp32's CI.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from study.pipeline.config import PROJECT_ROOT, default_choices, project_path

N_BOOT = 10_000


def sweep_command(outputs: Path, seeds: int, episodes: int, regime: str, policy: str | None) -> list[str]:
    """The `study.run` multirun of the check: both precisions, seeds 0..seeds-1, one policy class."""
    return [
        sys.executable,
        "-m",
        "study.run",
        "-m",
        "metric=oracle",
        f"regime={regime}",
        f"seed=range(0,{seeds})",
        "policy.precision=fp32,bf16",
        *([f"policy={policy}"] if policy else []),
        f"scale.n_eval={episodes}",
        "rerun=off",
        "hydra/launcher=batched",
        f"paths.outputs={outputs}",
    ]


def run_sweep(outputs: Path, seeds: int, episodes: int, regime: str, policy: str | None = None) -> None:
    command = sweep_command(outputs, seeds, episodes, regime, policy)
    env = os.environ | {"RERUN_ANALYTICS": "0"}
    subprocess.run(command, cwd=PROJECT_ROOT, env=env, check=True)


def of_policy(results: pd.DataFrame, policy: str | None) -> pd.Series:
    """Rows of the default learner (no `policy` variant key) or of the `conf/policy` option `policy`."""
    if policy == default_choices()["policy"]:  # the default learner's jobs carry no policy key
        policy = None
    saved = results["policy"] if "policy" in results else pd.Series(None, index=results.index, dtype=object)
    return saved.isna() if policy is None else saved == policy


def bootstrap_ci(values: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """95% percentile interval of the mean over resampled seeds."""
    means = values[rng.integers(0, len(values), size=(N_BOOT, len(values)))].mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return float(low), float(high)


def compare(results: pd.DataFrame) -> tuple[pd.DataFrame, bool]:
    """One row per precision and one for the paired difference; True if bf16's mean is in fp32's CI."""
    wide = results.pivot_table(index="seed", columns="precision", values="success_rate_large").dropna()
    rng = np.random.default_rng(0)
    rows = []
    series = {"fp32": wide["fp32"], "bf16": wide["bf16"], "bf16 - fp32": wide["bf16"] - wide["fp32"]}
    for name, values in series.items():
        low, high = bootstrap_ci(values.to_numpy(), rng)
        rows.append({"": name, "mean success": values.mean(), "95% CI low": low, "95% CI high": high})
    table = pd.DataFrame(rows).set_index("")
    fp32 = table.loc["fp32"]
    holds = bool(fp32["95% CI low"] <= table.loc["bf16", "mean success"] <= fp32["95% CI high"])
    return table, holds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--outputs", default="outputs/precision")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--episodes", type=int, default=500, help="the large evaluation set's size")
    parser.add_argument("--regime", default="subtle")
    parser.add_argument("--policy", default=None, help="a conf/policy option (default: the default learner)")
    args = parser.parse_args(argv)
    outputs = Path(project_path(args.outputs))
    run_sweep(outputs, args.seeds, args.episodes, args.regime, args.policy)
    results = pd.read_parquet(outputs / "results.parquet")
    results = results[(results["metric"] == "oracle") & (results["n_eval_large"] == args.episodes)]
    results = results[of_policy(results, args.policy)]
    results = results.assign(precision=results["precision"].astype(str))
    table, holds = compare(results)
    text = table.to_markdown(floatfmt=".3f") if _has_tabulate() else table.round(3).to_string()
    n = results["seed"].nunique()
    learner = args.policy or default_choices()["policy"]
    print(
        f"clean success (oracle, N=150, {args.episodes} episodes), {n} seeds, regime {args.regime}, {learner}"
    )
    print(text)
    print(f"bf16 mean inside fp32's 95% CI: {'yes' if holds else 'NO'}")
    (outputs / "precision_check.md").write_text(text + f"\n\nbf16 mean inside fp32's 95% CI: {holds}\n")
    return 0 if holds else 1


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return False
    return True


if __name__ == "__main__":
    raise SystemExit(main())
