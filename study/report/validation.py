"""The instrument page's logic (notebooks/06_instrument.py): the saved validation, the sentences
it supports, and the large evaluation of a sweep's own jobs. Reads outputs only.

Words: an *instrument* is the simulator and learner that measure the claims (`conf/instrument/`,
`sim` x `policy`); its *validation* is the check that it measures well (`python -m study.validate`,
written to <outputs>/validate/). This module reads a validation."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from study.data.demos import CLEAN
from study.evaluate.outcomes import FAILURE_MODES
from study.pipeline import layout
from study.pipeline.config import default_choices
from study.validate.summary import EXPERT_BAR, MEAN_RANGE, SD_BAR

TABLES = ("instrument", "jobs", "expert")


@dataclass
class Validation:
    folder: Path
    table: pd.DataFrame  # one row per (sim, policy, condition)
    jobs: pd.DataFrame  # one row per job
    expert: pd.DataFrame  # the scripted expert per gripper model

    @property
    def empty(self) -> bool:
        return self.table.empty


def load_validation(outputs: Path) -> Validation:
    """The check saved under <outputs>/validate (empty frames where a table is missing)."""
    folder = layout.validate_dir(outputs)
    frames = {}
    for name in TABLES:
        path = folder / f"{name}.parquet"
        frames[name] = pd.read_parquet(path) if path.exists() else pd.DataFrame()
    return Validation(folder, frames["instrument"], frames["jobs"], frames["expert"])


def default_option() -> tuple[str, str]:
    """The (sim, policy) options conf/config.yaml's defaults list picks."""
    choices = default_choices()
    return choices["sim"], choices["policy"]


def validation_note(inst: Validation) -> str:
    if inst.empty:
        return (
            f"**No instrument check found** in `{inst.folder}`: this page has nothing to show. "
            "Run `make validate` (or `python -m study.validate --outputs <this outputs folder>`) first."
        )
    options = inst.table[["sim", "policy"]].drop_duplicates()
    seeds = sorted(inst.jobs["seed"].unique()) if "seed" in inst.jobs else []
    return (
        f"Validation check in `{inst.folder}`: {len(inst.jobs)} jobs, {len(options)} gripper x learner "
        f"option(s), seeds {seeds[0]}..{seeds[-1]} ({len(seeds)}), "
        f"{int(inst.table['n_eval'].max())} evaluation episodes each."
        if seeds
        else f"Validation check in `{inst.folder}`."
    )


def clean_rows(table: pd.DataFrame) -> pd.DataFrame:
    columns = ["sim", "policy", "n_seeds", "success", "sd_seeds", "sd_binomial", *FAILURE_MODES, "meets_bar"]
    return table.loc[table["condition"] == CLEAN, [c for c in columns if c in table]]


def effect_rows(table: pd.DataFrame) -> pd.DataFrame:
    """Success and effect (points vs clean, paired by seed) of each injector alone at 40%."""
    columns = ["sim", "policy", "condition", "success", "effect", "effect_se", *FAILURE_MODES]
    return table.loc[table["condition"] != CLEAN, [c for c in columns if c in table]]


def validation_sentences(inst: Validation, sim: str, policy: str) -> list[str]:
    """Sentences computed from the check for one option (the default, usually)."""
    if inst.empty:
        return []
    out = []
    for row in inst.expert.itertuples(index=False):
        holds = "meets" if row.expert_success >= EXPERT_BAR else "misses"
        out.append(
            f"The scripted expert succeeds on {row.expert_success:.1%} of {row.episodes} episodes under "
            f"`sim={row.sim}` ({row.gripper} gripper): it {holds} the {EXPERT_BAR:.0%} bar."
        )
    rows = inst.table[(inst.table["sim"] == sim) & (inst.table["policy"] == policy)].set_index("condition")
    if CLEAN not in rows.index:
        return [*out, f"The check holds no clean jobs for `sim={sim} policy={policy}`."]
    c = rows.loc[CLEAN]
    low, high = MEAN_RANGE
    met = c["sd_seeds"] <= SD_BAR and low <= c["success"] <= high
    out.append(
        f"With `sim={sim} policy={policy}`, clean success is {c['success']:.1f}% over {int(c['n_seeds'])} "
        f"seeds (between-seed sd {c['sd_seeds']:.1f} points, binomial sd {c['sd_binomial']:.1f}); the bar "
        f"(sd <= {SD_BAR:g}, mean in [{low:g}, {high:g}]%) is {'met' if met else 'not met'}."
    )
    for condition, r in rows.drop(index=CLEAN).iterrows():
        out.append(
            f"40% `{condition}` changes success by {r['effect']:+.1f} ± {r['effect_se']:.1f} points "
            f"(to {r['success']:.1f}%)."
        )
    return out


def large_eval_table(results: pd.DataFrame) -> pd.DataFrame:
    """A sweep's jobs: protocol success (n_rollouts) beside the large evaluation, seed means, in %."""
    if "success_rate_large" not in results or results["success_rate_large"].isna().all():
        return pd.DataFrame()
    columns = ["success_rate", "success_rate_large", *[f"failure_{m}" for m in FAILURE_MODES]]
    present = [c for c in columns if c in results]
    table = results.groupby(["regime", "metric"])[present].mean() * 100.0
    return table.rename(
        columns={"success_rate": "success (protocol)", "success_rate_large": "success (large)"}
    )
