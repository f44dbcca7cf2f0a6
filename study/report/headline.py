"""Rewrite the README's headline table from a sweep's results, beside the paper's numbers.

    python -m study.report.headline --outputs DIR --readme README.md [--allow-smoke]

Replaces the text between `<!-- headline:start -->` and `<!-- headline:end -->` with the
default instrument's table, and between `<!-- claims-map:start -->` and `<!-- claims-map:end -->`
with the claims map (claims x instrument variants, `study.report.robustness.claims_map`).
A smoke-scale sweep is refused (exit 2) unless --allow-smoke: smoke numbers are
meaningless as headline results. Missing markers also exit 2, naming them.
"""

from __future__ import annotations

import argparse
import datetime as dt
import sys
from pathlib import Path

import pandas as pd

from study.cli import one_line_errors
from study.metrics import DETECTORS, LABELS
from study.pipeline.config import project_path
from study.report import length, readings
from study.report import reference as ref
from study.report.claims import claims
from study.report.results import load_results, paper_grid, reported_conditions, seeds_of, stale_note
from study.report.robustness import claims_map
from study.report.tables import fmt_mean_sd, summary

START, END = "<!-- headline:start -->", "<!-- headline:end -->"
MAP_START, MAP_END = "<!-- claims-map:start -->", "<!-- claims-map:end -->"
READ_START, READ_END = "<!-- readings:start -->", "<!-- readings:end -->"
LENGTH_START, LENGTH_END = "<!-- length-claims:start -->", "<!-- length-claims:end -->"


class HeadlineError(Exception):
    """A refusal with a message for the user (exit code 2)."""


def _cell(stats: pd.DataFrame, regime: str, metric: str, digits: int) -> str:
    row = stats[(stats["regime"] == regime) & (stats["metric"] == metric)]
    if row.empty:
        return "—"
    return fmt_mean_sd(float(row["mean"].iloc[0]), float(row["sd"].iloc[0]), digits)


def _paper(quantity: str, regime: str, metric: str, digits: int) -> str:
    value = ref.reference(quantity, regime, metric)
    return fmt_mean_sd(value.mean, value.sd, digits) if value else "—"


def run_date(outputs: Path, results: pd.DataFrame) -> str:
    """Date of the newest result.json of the sweep (today if none can be found)."""
    stamps = [
        (outputs / str(p) / "result.json").stat().st_mtime
        for p in results.get("path", pd.Series(dtype=str)).dropna()
        if (outputs / str(p) / "result.json").exists()
    ]
    when = dt.datetime.fromtimestamp(max(stamps)) if stamps else dt.datetime.now()
    return when.strftime("%Y-%m-%d")


def headline_block(results: pd.DataFrame, date: str) -> str:
    """The markdown table (one row per metric) and a provenance line."""
    auroc, success = summary(results, "auroc"), summary(results, "success")
    lines = [
        "| metric | AUROC subtle (ours) | paper | AUROC structural (ours) | paper "
        "| success structural % (ours) | paper |",
        "|---|---|---|---|---|---|---|",
    ]
    for metric in reported_conditions(results):
        det = metric in DETECTORS
        cells = [
            _cell(auroc, "subtle", metric, 3) if det else "—",
            _paper("auroc", "subtle", metric, 3),
            _cell(auroc, "structural", metric, 3) if det else "—",
            _paper("auroc", "structural", metric, 3),
            _cell(success, "structural", metric, 1),
            _paper("success", "structural", metric, 1),
        ]
        lines.append(f"| {LABELS[metric]} | " + " | ".join(cells) + " |")
    scales = ", ".join(sorted(str(s) for s in results["scale"].dropna().unique()))
    seeds = seeds_of(results)
    lines.append("")
    lines.append(
        f"Run of {date}: scale `{scales}`, {len(seeds)} seed(s) ({', '.join(map(str, seeds))}), "
        f"{len(results)} finished jobs; mean ± sd over seeds (population sd, as the paper). "
        "Paper: its Tables I, II and IV (`study/report/reference.py`)."
    )
    return "\n".join(lines)


def claims_map_block(everything: pd.DataFrame, sources: pd.DataFrame | None = None) -> str:
    """The claims map as markdown: one row per claim, one column per instrument that ran the full grid."""
    table = claims_map(everything, sources=sources)
    if table.empty:
        return "_No instrument variant has a complete paper grid yet: run `make claims-map`._"
    statements = {c.cid: c.statement for c in claims()}
    lines = ["| claim | " + " | ".join(table.columns) + " |", "|---" * (len(table.columns) + 1) + "|"]
    for key, row in table.iterrows():
        lines.append(f"| {key}: {statements.get(key, '')} | " + " | ".join(row) + " |")
    lines += [
        "",
        "yes / no / inconclusive: the claim's margin CI (95%, bootstrap over seeds) lies above 0 / at or "
        "below 0 / straddles it. Columns: `conf/instrument/` and `conf/reading/` options (default = the "
        "default instrument under reading `ours`), `diffusion` (`policy=diffusion`, `make policy-class`) and "
        "`fetch` (`make fetch`) where their grids ran; each is judged on its own seeds. `paper_fit` was "
        "fitted to the paper's detection tables only (`python -m study.fit`): its C1-C4 and C10 are "
        "fitted, its downstream claims C5-C9 predictions.",
    ]
    return "\n".join(lines)


def rewrite(text: str, block: str, start_mark: str = START, end_mark: str = END) -> str:
    """`text` with the content between two markers replaced by `block`."""
    start, end = text.find(start_mark), text.find(end_mark)
    if start < 0 or end < 0 or end < start:
        raise HeadlineError(
            f"README lacks the markers {start_mark} ... {end_mark} (in that order); add them first"
        )
    return text[: start + len(start_mark)] + "\n" + block + "\n" + text[end:]


def update_readme(outputs: Path, readme: Path, allow_smoke: bool = False) -> str:
    """Rewrite the README block; raises HeadlineError on a refusal. Returns the new block."""
    everything = load_results(outputs, variant=None)
    results = paper_grid(everything[everything["variant"] == ""])
    if results.empty:
        raise HeadlineError(f"no finished jobs in {outputs}: run a sweep, then `python -m study.aggregate`")
    scales = set(results["scale"].dropna().astype(str))
    if "smoke" in scales and not allow_smoke:
        raise HeadlineError(
            f"{outputs} holds smoke-scale results, which are not headline numbers; "
            "run the paper-scale sweep or pass --allow-smoke"
        )
    if not readme.exists():
        raise HeadlineError(f"{readme} does not exist")
    block = headline_block(results, run_date(outputs, results))
    text = rewrite(readme.read_text(encoding="utf-8"), block)
    text = rewrite(text, claims_map_block(everything, readings.job_sources(outputs)), MAP_START, MAP_END)
    readme.write_text(text, encoding="utf-8")
    return block


def readings_block(outputs: Path) -> str:
    """The fitted readings beside the paper, entry by entry, from `python -m study.fit`'s outputs."""
    fit = readings.fit_outputs(outputs)
    if fit is None:
        raise HeadlineError(f"no fit in {outputs}: run `make fit` (python -m study.fit) first")
    res = fit["residuals"]
    table = readings.entry_table(res)
    lines = [
        "| entry | paper | " + " | ".join(table.columns[1:]) + " |",
        "|---" * (len(table.columns) + 1) + "|",
    ]
    lines += [f"| {key} | " + " | ".join(str(v) for v in row) + " |" for key, row in table.iterrows()]
    counts = ", ".join(f"{reading} {n}" for reading, n in readings.within_counts(res).items())
    seeds = sorted(res["n_seeds"].unique())
    lines += [
        "",
        f"Held-out mean ± sd over {seeds[0]} seeds (residual to the paper, its 95% bootstrap CI; ✓ within "
        f"±0.05). Entries within ±0.05, of 14: {counts}. `paper_fit` was fitted on other seeds "
        "(`python -m study.fit`, detection only); written by `make fit` from `outputs/fit/`.",
    ]
    return "\n".join(lines)


def length_block(outputs: Path) -> str:
    """C11-C13 per testbed, from the length study's and the follow-up protocol's jobs."""
    results = load_results(outputs, variant=None)
    jobs, trained = length.length_jobs(results), length.followup_jobs(results)
    if jobs.empty and trained.empty:
        raise HeadlineError(f"no length-study jobs in {outputs}: run `make length` and `make followup` first")
    table = length.auroc_table(jobs) if not jobs.empty else None
    testbeds = sorted(set(jobs["testbed"]) | set(trained["testbed"]))
    verdicts: dict[str, dict[str, str]] = {claim: {} for claim in length.CLAIMS}
    for testbed in testbeds:
        seeds = jobs.loc[jobs["testbed"] == testbed, "seed"].nunique()
        if table is not None and testbed in set(jobs["testbed"]):
            first = length.c11(table, testbed)
            verdicts["C11"][testbed] = f"{first['verdict']} ({seeds} seeds)"
            second = length.c12(jobs, first["reaching"], testbed)
            verdicts["C12"][testbed] = f"{second['verdict']} ({seeds} seeds)"
        third = length.c13(trained, testbed)
        runs = trained.loc[trained["testbed"] == testbed, "seed"].nunique()
        verdicts["C13"][testbed] = f"{third['verdict']} ({runs} seeds)" if runs else "not run"
    lines = ["| claim | " + " | ".join(testbeds) + " |", "|---" * (len(testbeds) + 1) + "|"]
    for claim, statement in length.CLAIMS.items():
        cells = [verdicts[claim].get(t, "not run") for t in testbeds]
        lines.append(f"| {claim}: {statement} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Rules: `docs/decisions.md`, episode length (C11-C12's written before `make length` ran); each "
        "verdict's metrics and CIs on page 12 of the book. Written by `make length` / `make followup` from "
        "`outputs/`.",
    ]
    return "\n".join(lines)


def update_length(outputs: Path, readme: Path) -> str:
    """Rewrite the README's length-claims block from the outputs; returns the block."""
    block = length_block(outputs)
    readme.write_text(
        rewrite(readme.read_text(encoding="utf-8"), block, LENGTH_START, LENGTH_END), encoding="utf-8"
    )
    return block


def update_readings(outputs: Path, readme: Path) -> str:
    """Rewrite the README's readings block from the fit's outputs; returns the block."""
    block = readings_block(outputs)
    readme.write_text(
        rewrite(readme.read_text(encoding="utf-8"), block, READ_START, READ_END), encoding="utf-8"
    )
    return block


@one_line_errors("study.report.headline")
def main(argv: list[str] | None = None) -> int:
    fmt = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=fmt)
    parser.add_argument("--outputs", default="outputs", help="sweep folder (relative: from the project root)")
    parser.add_argument("--readme", default="README.md", help="file holding the headline markers")
    parser.add_argument("--allow-smoke", action="store_true", help="accept smoke-scale results")
    parser.add_argument("--readings", action="store_true", help="rewrite only the readings block (make fit)")
    parser.add_argument("--length", action="store_true", help="rewrite only the length claims (make length)")
    args = parser.parse_args(argv)
    outputs = Path(project_path(args.outputs))
    if note := stale_note(outputs):  # the blocks are computed from the job folders then
        print(note, file=sys.stderr)
    try:
        if args.length:
            update_length(outputs, Path(args.readme))
            print(f"length claims in {args.readme} rewritten from {outputs}")
            return 0
        if args.readings:
            update_readings(outputs, Path(args.readme))
            print(f"readings table in {args.readme} rewritten from {outputs / readings.FIT_DIR}")
            return 0
        update_readme(outputs, Path(args.readme), args.allow_smoke)
    except HeadlineError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"headline table in {args.readme} rewritten from {outputs}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
