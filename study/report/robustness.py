"""The robustness study's claims map: each claim's verdict under each testbed, learner and reading.

Its two other studies have modules of their own: dose-response (`study.report.dose`) and
severity (`study.report.severity`). Computed from a sweep's saved results with the same seed
bootstrap as the claims page; nothing here simulates or trains.
"""

from __future__ import annotations

import pandas as pd

from study.metrics import PAPER_CONDITIONS
from study.pipeline.config import CONF, composed, default_choices
from study.pipeline.variant import NAMED, current_variant, variant_name
from study.report.bootstrap import BOOT_SEED, N_BOOT
from study.report.policy_class import GENERATIVE
from study.report.readings import with_shared_jobs
from study.report.results import REGIMES, paper_grid
from study.report.testbeds import FETCH, fetch_variant
from study.report.verdicts import check_claims

DEFAULT_VARIANT = "default"  # how the claims map names the default testbed and learner


def instrument_names() -> dict[str, str]:
    """Job variant -> the `conf/instrument` or `conf/reading` option that makes it ("" -> "default"):
    the claims map's column names. The variant is built as `study.pipeline.variant` builds a job's."""
    names = {variant_name({"reading": p.stem}): p.stem for p in sorted((CONF / "reading").glob("*.yaml"))}
    names.pop("reading=ours", None)  # ours is the default reading: its jobs are the default column
    names[variant_name({"policy": GENERATIVE})] = GENERATIVE  # the second policy class's grid
    names[fetch_variant()] = FETCH  # the physics-engine testbed's grid (`make fetch`)
    defaults = default_choices()
    for path in sorted((CONF / "instrument").glob("*.yaml")):
        choices = composed([f"+instrument={path.stem}"], hydra=True).hydra.runtime.choices
        named = {g: str(choices[g]) for g in NAMED if g in choices and str(choices[g]) != defaults.get(g)}
        names[variant_name(named)] = path.stem
    return names


def is_paper_grid(results: pd.DataFrame) -> bool:
    """True if the table holds every (paper regime, condition) of the paper's grid at least once."""
    have = set(zip(results["regime"], results["metric"], strict=True))
    return {(r, m) for r in REGIMES for m in PAPER_CONDITIONS} <= have


def claims_map(
    results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED, sources: pd.DataFrame | None = None
) -> pd.DataFrame:
    """Claims C1..C10 (rows) x testbed/learner variants (columns) -> 'yes' / 'no' / 'inconclusive'.

    `results` holds every variant (load it with `variant=None`); only full jobs count, and each
    variant is judged on its own paper-grid jobs and seeds with the same bootstrap as the claims page
    (a dose sweep's anchor and single-injector regimes share the default variant but not its grid).
    `sources` (`readings.job_sources`) lets a reading count the jobs it shares with an earlier one.
    """
    data = paper_grid(with_shared_jobs(results, sources))
    data = data[data["success"].notna()] if "success" in data else data
    data = data.assign(variant=data["variant"].fillna("").map(current_variant))  # old folders' names
    columns, names = {}, instrument_names()
    for variant, part in data.groupby(data["variant"].fillna(""), sort=True):
        if not is_paper_grid(part):
            continue  # a dose or severity variant: not the paper's grid, so no claims to judge
        checked = check_claims(part, n_boot, seed).set_index("claim")
        columns[names.get(variant, variant or DEFAULT_VARIANT)] = checked["holds"] + checked["n_seeds"].map(
            " ({} seeds)".format
        )
    return pd.DataFrame(columns)


def claims_map_sentence(table: pd.DataFrame) -> str:
    """Which claims keep their verdict across the instruments of the map and which change it."""
    if table.empty:
        return "No instrument variant has a complete paper grid in this sweep: run `make claims-map`."
    verdicts = table.apply(lambda col: col.str.split(" ").str[0])
    stable = verdicts.nunique(axis=1) == 1
    same = ", ".join(f"{c} ({verdicts.loc[c].iloc[0]})" for c in verdicts.index[stable]) or "none"
    moved = ", ".join(
        f"{c} ({', '.join(f'{v}: {verdicts.loc[c, v]}' for v in verdicts.columns)})"
        for c in verdicts.index[~stable]
    )
    text = (
        f"Over {len(table.columns)} instrument(s) ({', '.join(table.columns)}): the same verdict for {same}."
    )
    return text + (f" A different verdict for {moved}." if moved else "")
