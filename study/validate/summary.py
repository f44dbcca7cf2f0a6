"""The instrument check's tables: one row per (gripper model, learner option, condition), and the
scripted expert's success under each gripper model.

Success is the large evaluation's (`success_rate_large`, in percent). `sd_seeds` is the sample sd
over training seeds (what a different seed would change); `sd_binomial` the evaluation's own
noise for one seed, sqrt(p (1 - p) / n_eval). For a contaminated condition, `effect` is the mean
over seeds of (its success - the clean success of the same seed), with its standard error.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from study.data.defects import Plan, run_expert
from study.data.demos import CLEAN
from study.evaluate.outcomes import FAILURE_MODES
from study.pipeline.config import composed, world_of

GROUP = ["sim", "policy", "condition"]
SD_BAR = 6.0  # the bar on the between-seed sd of clean success (points)
MEAN_RANGE = (50.0, 90.0)  # clean success off the floor and the ceiling, so harm and help both show
EXPERT_BAR = 0.99  # the expert's success every gripper model must keep
EXPERT_EPISODES = 1000
EXPERT_SEED = 2024


def instrument_table(jobs: pd.DataFrame) -> pd.DataFrame:
    """Summary rows of the check from its per-job rows (see the module docstring for the columns)."""
    if jobs.empty:
        return pd.DataFrame(columns=[*GROUP, "n_seeds", "success", "sd_seeds", "sd_binomial"])
    jobs = jobs.assign(success=100.0 * jobs["success_rate_large"].astype(float))
    rows = []
    for (sim, policy, condition), part in jobs.groupby(GROUP, sort=False):
        p, n_eval = part["success"].mean() / 100.0, part["n_eval_large"].astype(float).mean()
        row = {
            "sim": sim,
            "policy": policy,
            "condition": condition,
            "n_seeds": len(part),
            "n_eval": int(n_eval),
            "success": part["success"].mean(),
            "sd_seeds": part["success"].std(ddof=1) if len(part) > 1 else np.nan,
            "sd_binomial": 100.0 * np.sqrt(p * (1 - p) / n_eval),
            "success_min": part["success"].min(),
            "success_max": part["success"].max(),
            "success_protocol": 100.0 * part["success_rate"].astype(float).mean(),
        }
        row |= {mode: 100.0 * part[f"failure_{mode}"].mean() for mode in FAILURE_MODES}
        row["job_seconds"] = part["total_seconds"].mean()
        rows.append(row | _effect(jobs, sim, policy, part))
    return pd.DataFrame(rows)


def _effect(jobs: pd.DataFrame, sim: str, policy: str, part: pd.DataFrame) -> dict[str, float]:
    """Paired by seed: the contaminated minus the clean success of the same (sim, policy, seed)."""
    clean = jobs[(jobs["sim"] == sim) & (jobs["policy"] == policy) & (jobs["condition"] == CLEAN)]
    paired = part.merge(clean[["seed", "success"]], on="seed", suffixes=("", "_clean"))
    if part["condition"].iloc[0] == CLEAN or paired.empty:
        return {"effect": np.nan, "effect_se": np.nan}
    diff = paired["success"] - paired["success_clean"]
    se = diff.std(ddof=1) / np.sqrt(len(diff)) if len(diff) > 1 else np.nan
    return {"effect": diff.mean(), "effect_se": se}


def meets_bar(table: pd.DataFrame) -> pd.Series:
    """For clean rows: between-seed sd <= SD_BAR and mean in MEAN_RANGE (NaN for other rows)."""
    low, high = MEAN_RANGE
    ok = (table["sd_seeds"] <= SD_BAR) & table["success"].between(low, high)
    return ok.where(table["condition"] == CLEAN)


def expert_table(sims: Sequence[str]) -> pd.DataFrame:
    """The scripted expert's success on EXPERT_EPISODES clean episodes under each gripper model."""
    rows = []
    for name in sims:
        cfg = composed([f"sim={name}"])
        testbed = world_of(OmegaConf.to_object(cfg))
        rng = np.random.default_rng(EXPERT_SEED)
        plan = Plan.clean(EXPERT_EPISODES, testbed.horizon, testbed.layout.action_dim)
        success = run_expert(testbed, rng, plan).success
        rate = float(success.mean())
        rows.append(
            {"sim": name, "gripper": str(cfg.sim.gripper), "episodes": len(success), "expert_success": rate}
        )
    table = pd.DataFrame(rows)
    return table.assign(meets_bar=table["expert_success"] >= EXPERT_BAR)
