"""The book's front matter, computed from a sweep: the landing page and each page's provenance box.

The landing page states the question, the protocol in one paragraph (its sizes read from
the sweep), the headline table, and the claims map: each claim's verdict here, linked to
the page that tests it and the figures and tables that show it. Nothing on it is typed
from a result; a "How this was computed" box says which sweep and which code made a page.
"""

from __future__ import annotations

import datetime as dt
import subprocess
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from study.data.defects import PAPER_REGIMES
from study.metrics import DETECTORS, LABELS
from study.pipeline.config import PROJECT_ROOT
from study.report.headline import headline_block, run_date
from study.report.myst import markdown_table
from study.report.results import expected_grid, pool_composition, run_info, seeds_of
from study.report.verdicts import check_claims, claim_anchor, evidence_refs

BOX_CLASS = "how-computed"  # the browser test finds the box by this class
RUNNER = "python -m study.report.book"


@dataclass(frozen=True)
class Chapter:
    """One executed notebook: its docname (file stem), title, run time and error, if any."""

    stem: str
    title: str
    seconds: float
    error: str | None = None
    source: Path | None = None
    executed: str = ""


def commit() -> str:
    """The checkout's commit (short hash, '+ uncommitted changes' if tracked files differ)."""

    def git(*args: str) -> str:
        run = subprocess.run(["git", "-C", str(PROJECT_ROOT), *args], capture_output=True, text=True)
        return run.stdout.strip() if run.returncode == 0 else ""

    head = git("rev-parse", "--short=10", "HEAD")
    if not head:
        return "unknown (not a git checkout)"
    return head + (" + uncommitted changes" if git("status", "--porcelain", "--untracked-files=no") else "")


def sweep_facts(outputs: Path, results: pd.DataFrame) -> list[tuple[str, str]]:
    """(name, value) lines that identify a sweep: folder, scale, seeds, jobs, when it finished."""
    seeds = seeds_of(results)
    scales = ", ".join(sorted(str(s) for s in results["scale"].dropna().unique())) or "unknown"
    expected = len(expected_grid(results))
    return [
        ("Outputs", f"`{outputs}`"),
        ("Sweep", f"scale `{scales}`, {len(seeds)} seed(s) ({', '.join(map(str, seeds)) or 'none'})"),
        ("Jobs", f"{len(results)} finished of {expected} in the grid"),
        ("Sweep finished", run_date(outputs, results) if len(results) else "—"),
        ("Commit", f"`{commit()}`"),
    ]


def provenance_box(facts: Sequence[tuple[str, str]], page: Sequence[tuple[str, str]] = ()) -> str:
    """A MyST admonition listing the sweep's facts and the page's own (source, when, how long)."""
    lines = "\n".join(f"- **{name}:** {value}" for name, value in (*facts, *page))
    return f":::{{admonition}} How this was computed\n:class: note {BOX_CLASS}\n\n{lines}\n:::\n"


def chapter_facts(chapter: Chapter) -> list[tuple[str, str]]:
    source: object = chapter.source or chapter.stem
    if chapter.source and chapter.source.is_relative_to(PROJECT_ROOT):
        source = chapter.source.relative_to(PROJECT_ROOT)
    status = f", **failed**: {chapter.error}" if chapter.error else ""
    return [
        ("This page", f"`{source}`, executed {chapter.executed} in {chapter.seconds:.1f} s{status}"),
        ("Built by", f"`{RUNNER}`, which executes the notebook on the outputs above and builds this book"),
    ]


def _values(info: dict[str, object], key: str, fmt: str = "{}") -> str:
    values = info.get(key) or []
    return " / ".join(fmt.format(v) for v in values) if isinstance(values, list) and values else "?"


def _defective_share(outputs: Path, results: pd.DataFrame) -> str:
    from study.data import CLEAN

    shares = []
    for regime in PAPER_REGIMES:
        if (kinds := pool_composition(outputs, results, regime)) is not None:
            shares.append(1.0 - kinds.get(CLEAN, 0) / kinds.sum())
    return " / ".join(sorted({f"{s:.0%}" for s in shares})) or "a fixed share"


def _words(items: Iterable[str]) -> str:
    """'a', 'a and b', 'a, b and c'."""
    items = list(items)
    return " and ".join(items) if len(items) < 3 else ", ".join(items[:-1]) + " and " + items[-1]


def protocol(outputs: Path, results: pd.DataFrame) -> str:
    """The protocol in one paragraph, with this sweep's sizes."""
    info = run_info(outputs, results[results["metric"].isin(DETECTORS)])  # oracle, none keep other shares
    share = _defective_share(outputs, results)
    subtle, structural = (_words(d.replace("_", " ") for d in PAPER_REGIMES[r]) for r in PAPER_REGIMES)
    return (
        f"A scripted expert records a pool of {_values(info, 'pool_size')} pick-and-place demonstrations "
        f"for each regime and seed, and {share} of them are made defective: in the "
        f"*subtle* regime by {subtle}, in the *structural* regime by {structural}. Each of the "
        f"{len(DETECTORS)} curation metrics scores every demonstration without seeing which are defective. "
        "A metric is then judged twice: by the detection AUROC of its scores against the hidden labels, "
        f"and by the success, over {_values(info, 'n_rollouts')} rollouts, of a behaviour-cloning policy "
        f"trained on {_values(info, 'n_train_demos')} demonstrations drawn from the "
        f"{_values(info, 'keep_fraction', '{:.0%}')} of the pool the metric keeps. Training on the clean "
        "demonstrations only (the oracle) and on the whole pool (no curation) bracket that success."
    )


def claim_pages(chapters: Sequence[Chapter], source_dir: Path) -> dict[str, Chapter]:
    """Which chapter anchors each claim's verdict, read from the executed notebooks' outputs."""
    import nbformat

    found: dict[str, Chapter] = {}
    for chapter in chapters:
        path = source_dir / f"{chapter.stem}.ipynb"
        if not path.exists():
            continue
        text = "\n".join(
            str(out.get("data", {}).get("text/markdown", ""))
            for cell in nbformat.read(path, as_version=4).cells
            for out in cell.get("outputs", [])
        )
        for cid in (f"C{i}" for i in range(1, 100)):
            if f"({claim_anchor(cid)})=" in text:
                found.setdefault(cid, chapter)
    return found


def claims_map(results: pd.DataFrame, pages: dict[str, Chapter]) -> str:
    """The claims map: a numbered table, one row per claim, with links to where it is tested."""
    rows = []
    for _, row in check_claims(results).iterrows():
        page = pages.get(row["claim"])
        rows.append(
            {
                "claim": f"**{row['claim']}**",
                "the paper says": row["statement"],
                "here": f"**{row['holds']}**",
                "tested on": f"{{ref}}`{page.title} <{claim_anchor(row['claim'])}>`" if page else "—",
                "shown in": evidence_refs(row["evidence"]) or "—",
            }
        )
    body = markdown_table(pd.DataFrame(rows), index=False)
    caption = (
        "The claims map: the paper's claims, the verdict on this sweep (yes, no or inconclusive, from a "
        "seed bootstrap), the page that tests each one and the figures and tables that show it"
    )
    return f":::{{table}} {caption}\n:name: tab-claims-map\n\n{body}\n:::\n"


def headline(outputs: Path, results: pd.DataFrame) -> str:
    table, _, run = headline_block(results, run_date(outputs, results)).partition("\n\n")
    caption = "Headline: detection AUROC and structural success, ours beside the paper's"
    return f":::{{table}} {caption}\n:name: tab-headline\n\n{table}\n:::\n\n{run}\n"


def landing_page(outputs: Path, results: pd.DataFrame, chapters: Sequence[Chapter], source_dir: Path) -> str:
    """index.md of the book: question, protocol, headline, claims map, provenance, chapters."""
    built = dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    toc = "\n".join(c.stem for c in chapters)
    facts = [*sweep_facts(outputs, results), ("Built", f"{built} by `{RUNNER}`")]
    return f"""# Which curation metric finds the demonstrations that actually hurt a policy?

Curation metrics score each demonstration in a pool so that the worst can be dropped before a
robot policy is trained on the rest. This book audits {len(DETECTORS)} of them
({", ".join(LABELS[m] for m in DETECTORS)}) on a simulated pick-and-place task whose defects are
injected on purpose, and so are known, and it checks each claim of the reference paper against this
sweep. Every number on every page is computed from the sweep's saved outputs.

## The protocol

{protocol(outputs, results)}

## Headline

{headline(outputs, results)}

## The claims map

{claims_map(results, claim_pages(chapters, source_dir))}

{provenance_box(facts)}

```{{toctree}}
:numbered:
:maxdepth: 1
:caption: Chapters

{toc}
```
"""
