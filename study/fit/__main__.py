"""`python -m study.fit`: fit the `paper_fit` reading to Tables I-II, then judge every reading held out.

    python -m study.fit                         # fit seeds 1000..1004, held-out seeds 0..9 (the study's)
    python -m study.fit --scale smoke --fit-seeds 1000 --heldout-seeds 0,1   # seconds, for a quick look

Writes the fitted reading to `conf/reading/paper_fit.yaml` (`reading=paper_fit` runs it; `--conf-dir`
and `--name` put it elsewhere) and, under `<outputs>/fit/`: `fit_entries.csv` (each entry on the fit
seeds), `option_effects.csv` (each choice alone), `unreachable.csv`, `conflicts.csv`,
`heldout_aurocs.csv` (reading x entry x seed), `residuals.csv` (per reading and entry, with CIs) and
`fit.json` (the choice, the seeds, the objective).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from pathlib import Path

import pandas as pd
import yaml

from study.atomic import write_text
from study.cli import one_line_errors
from study.fit.heldout import reading_aurocs, residuals
from study.fit.search import TOLERANCE, Fit, option_effects, search
from study.fit.tables import auroc_tables
from study.pipeline import layout
from study.pipeline.config import CONF, project_path

FIT_SEEDS = (1000, 1001, 1002, 1003, 1004)  # kept apart from the study's seeds 0..9 and the paper's 42, 0, 7
HELDOUT_SEEDS = tuple(range(10))
COMPARED = ("ours", "author_code")  # the readings judged beside the fitted one
NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]*")  # a config option's file stem: no path, no dot, not empty


def seeds(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of seeds") from None
    if not values or min(values) < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: give one or more seeds >= 0")
    return values


def parse(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m study.fit", description=__doc__.split("\n")[0])
    parser.add_argument(
        "--outputs", default="outputs", help="outputs folder (relative: from the project root)"
    )
    parser.add_argument("--fit-seeds", type=seeds, default=FIT_SEEDS, help="seeds the search sees")
    parser.add_argument("--heldout-seeds", type=seeds, default=HELDOUT_SEEDS, help="seeds it is judged on")
    parser.add_argument(
        "--tolerance", type=float, default=TOLERANCE, help="an entry within +-this reproduces"
    )
    parser.add_argument(
        "--scale", default="paper", choices=["paper", "smoke"], help="pool sizes (conf/scale)"
    )
    parser.add_argument("--name", default="paper_fit", help="the fitted reading's name (its file's stem)")
    parser.add_argument(
        "--conf-dir",
        default=str(CONF),
        help="config folder the fitted reading is written into, as reading/<name>.yaml (default: conf/)",
    )
    args = parser.parse_args(argv)
    if set(args.fit_seeds) & set(args.heldout_seeds):
        parser.error(
            f"--fit-seeds and --heldout-seeds share {sorted(set(args.fit_seeds) & set(args.heldout_seeds))}"
        )
    if not 0 < args.tolerance < 1:
        parser.error(f"--tolerance={args.tolerance} is out of range: allowed (0, 1)")
    problem = (
        name_problem(args.name, Path(args.conf_dir).resolve())
        or unwritable(Path(args.conf_dir).resolve() / "reading", "--conf-dir")
        or unwritable(Path(project_path(args.outputs)) / "fit", "--outputs")
    )
    if problem:  # checked before the search, which takes minutes: the fit must not end in a refusal
        parser.error(problem)
    return args


def built_in(name: str) -> bool:
    """A hand-written reading shipped in conf/reading/ (ours, author_code, followup). `paper_fit`
    (`fitted: true`) is the fit's own output, which `make fit` rewrites."""
    shipped = CONF / "reading" / f"{name}.yaml"
    if not shipped.is_file():
        return False
    reading = (yaml.safe_load(shipped.read_text()) or {}).get("reading", {})
    return reading.get("fitted") is not True


def name_problem(name: str, conf_dir: Path) -> str | None:
    """Why `--name` cannot name a fitted reading written into `conf_dir`, or None."""
    if not NAME.fullmatch(name):
        return (
            f"--name {name!r} is not a reading name: use letters, digits, '_' and '-' only (no path "
            "separators, not empty); the file is always <conf-dir>/reading/<name>.yaml"
        )
    if built_in(name):
        return (
            f"--name {name}: conf/reading/{name}.yaml is a built-in reading, written by hand; a fit never "
            "overwrites it. Choose another name, e.g. --name paper_fit_2"
        )
    if conf_dir != CONF.resolve() and (CONF / "reading" / f"{name}.yaml").is_file():
        return (  # the study's conf/ comes first on the search path: the held-out check would judge it
            f"--name {name}: conf/reading/{name}.yaml would shadow the fit written into --conf-dir "
            f"{conf_dir}, and the held-out check would judge the shipped reading; choose another name"
        )
    return None


def unwritable(folder: Path, flag: str) -> str | None:
    """Why files cannot be written into `folder` (created if missing), or None: tried with a real file,
    since permission bits do not tell of a read-only mount or a full disk."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-"):
            pass
    except OSError as err:
        reason = err.strerror or str(err)
        return f"{flag}: cannot write into {folder} ({reason}); make it writable or choose another {flag}"
    return None


def reading_yaml(fit: Fit, args: argparse.Namespace) -> str:
    """The fitted reading as a `conf/reading/` file, saying what it was fitted on."""
    defects, metrics = fit.reading()
    n_within = int(fit.fitted["within"].sum())
    body = {"reading": {"name": args.name, "fitted": True, "metrics": metrics}}
    if defects:
        body["defects"] = defects
    header = (
        "# @package _global_\n"
        "# FITTED, written by `python -m study.fit`: the reading (one option per open choice, conf/reading/\n"
        "# ours.yaml's choices being the first of each) whose detection AUROCs come closest to the paper's\n"
        f"# Tables I-II on the fit seeds {list(args.fit_seeds)} (scale {args.scale}): {n_within} of 14\n"
        f"# entries within +-{args.tolerance:g} there. It saw detection only: its downstream numbers are\n"
        "# predictions.\n"
        "# Held-out residuals (seeds the fit never saw): <outputs>/fit/residuals.csv, notebook 09_readings.\n"
    )
    return header + yaml.dump(body, Dumper=_PlainDumper, sort_keys=False, default_flow_style=None)


class _PlainDumper(yaml.SafeDumper):
    """Writes a value shared by two options twice, never as a YAML anchor and alias."""

    def ignore_aliases(self, data: object) -> bool:
        return True


@one_line_errors("study.fit")
def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    outputs = Path(project_path(args.outputs))
    cache, out = layout.cache_dir(outputs), outputs / "fit"
    overrides = [f"scale={args.scale}"]
    tables = auroc_tables(args.fit_seeds, cache, overrides)
    fit = search(tables, args.tolerance)
    conf_dir = Path(args.conf_dir).resolve()
    reading_file = conf_dir / "reading" / f"{args.name}.yaml"
    write_text(reading_file, reading_yaml(fit, args))
    n_within = int(fit.fitted["within"].sum())
    print(f"fitted reading -> {reading_file} ({n_within} of 14 within on the fit seeds)")
    if conf_dir != CONF.resolve():  # compose the held-out jobs with the reading where it was written
        overrides.append(f"hydra.searchpath=[file://{conf_dir}]")
    aurocs = reading_aurocs((*COMPARED, args.name), args.heldout_seeds, cache, overrides)
    table = residuals(aurocs, args.tolerance)
    out.mkdir(parents=True, exist_ok=True)
    for name, frame in {
        "fit_entries": fit.fitted,
        "option_effects": option_effects(tables),
        "unreachable": fit.unreachable,
        "conflicts": fit.conflicts,
        "heldout_aurocs": aurocs,
        "residuals": table,
    }.items():
        write_text(out / f"{name}.csv", frame.to_csv(index=False))
    summary = {
        "fit_seeds": list(args.fit_seeds),
        "heldout_seeds": list(args.heldout_seeds),
        "tolerance": args.tolerance,
        "scale": args.scale,
        "index": fit.index,
        "reading": dict(zip(("defects", "metrics"), fit.reading(), strict=True)),
        "within_heldout": {r: int(p["within"].sum()) for r, p in table.groupby("reading")},
    }
    write_text(out / "fit.json", json.dumps(summary, indent=2))
    with pd.option_context("display.width", 140, "display.max_rows", 60):
        print(
            table[["reading", "regime", "metric", "mean", "paper", "residual", "ci_low", "ci_high", "within"]]
        )
    print(f"entries within +-{args.tolerance:g} on held-out seeds: {summary['within_heldout']}  -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
