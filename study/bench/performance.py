"""`docs/performance.md`: the measured speed of each CPU class, written from `bench.json` by `make bench`.

The page holds one section per CPU class (AMX-BF16, AVX512_BF16, AVX2-only, ...). A bench run
rewrites its own class's section, dated and with the commit it measured, and keeps the others, so
figures from machines at hand on different days sit side by side without being mixed.
"""

from __future__ import annotations

import re
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from study.atomic import write_text
from study.pipeline.config import PROJECT_ROOT
from study.report.landing import commit  # the book's own: short hash, marked if tracked files differ

PAGE = PROJECT_ROOT / "docs" / "performance.md"
HEADER = """# Performance

Written by `make bench` (`study/bench/performance.py`) from its `bench.json`: one section per CPU
class, each rewritten by a bench run on a CPU of that class and dated with the commit it measured.
All timings are on one thread; training figures are CPU seconds. Read the ratios: a shared machine
drifts by 10-25% within an hour. Decisions drawn from these figures are in `docs/decisions.md`.
"""
SECTION = re.compile(r"^<!-- cpu-class: (?P<name>[^>]+) -->$", re.MULTILINE)


def _peaks(peaks: Mapping[str, float]) -> str:
    return ", ".join(f"{k.removeprefix('matmul_').removesuffix('_gflops')} {v:.0f}" for k, v in peaks.items())


def _table(rows: Mapping[str, Mapping[str, float]], columns: Mapping[str, str]) -> list[str]:
    lines = ["| | " + " | ".join(columns.values()) + " |", "|---" * (len(columns) + 1) + "|"]
    for name, row in rows.items():
        lines.append(f"| {name} | " + " | ".join(f"{row[key]:.3g}" for key in columns) + " |")
    return lines


def section(report: Mapping[str, Any], revision: str, day: str) -> str:
    """One CPU class's section of the page, from a bench report."""
    precision = report["precision"]
    grid = report["grid"]
    lines = [
        f"<!-- cpu-class: {precision['cpu_class']} -->",
        f"## {precision['cpu_class']}: {precision['cpu']}",
        "",
        f"Measured {day} at commit `{revision}` by `{report.get('command', 'make bench')}`, load average "
        f"{report.get('load', 'unknown')} at the start.",
        "",
        f"- `policy.precision=auto` chose **{precision['auto']}** here: the probe's stacked matmuls ran "
        f"{precision['speedup']:.2f}x faster in bf16 (bf16 is chosen at >= {precision['threshold']:g}x).",
        "- Matmul peaks (GFLOP/s, one thread): "
        + ", ".join(
            f"{k.removeprefix('matmul_').removesuffix('_gflops')} {v:.0f}" for k, v in report["peaks"].items()
        ),
        "",
        "Training step of the default learner (ms a policy-step; `ratio` against its precision's peak):",
        "",
        *_table(
            report["training"],
            {
                "ms_per_policy_step": "ms",
                "ratio_to_peak": "ratio to peak",
                "matmul_share_of_step": "matmuls' share",
                "speedup_vs_before": "vs fp32 x1",
            },
        ),
        "",
        f"- A paper-scale job (structural, kNN, recording on): {report['job']['job_cpu_seconds']:.1f} CPU s, "
        f"recording {report['job']['recording_mb']:.1f} MB.",
        f"- The paper grid (54 jobs, 2 cores), estimated: {grid['grid_minutes_2_cores_after']:.1f} min in "
        f"{grid['after_stack']} stacks, {grid['grid_minutes_2_cores_before']:.1f} min fp32 one policy a job "
        f"({grid['grid_after_over_before']:.2f}).",
        f"- The paper's seven metrics on 400 demos: {report['metrics_400_total_seconds']:.2f} s.",
    ]
    if "audit" in report:
        audit = report["audit"]
        timed = {k: v for k, v in audit.items() if k.endswith("_all_metrics_seconds")}
        lines.append(
            f"- Audit of {audit['n_episodes']} episodes through every metric: "
            + ", ".join(f"{k.removesuffix('_all_metrics_seconds')} {v:.1f} s" for k, v in timed.items())
            + "."
        )
    if "profile" in report:
        lines += ["", f"Where the {precision['auto']} x9 step goes (torch profiler, share of the step):", ""]
        lines += ["| op | share |", "|---|---|"]
        lines += [f"| `{op}` | {share:.1%} |" for op, share in report["profile"].items()]
    return "\n".join(lines) + "\n"


def sections(text: str) -> dict[str, str]:
    """The page's sections by CPU class, each from its marker to the next."""
    marks = list(SECTION.finditer(text))
    ends = [m.start() for m in marks[1:]] + [len(text)]
    return {m["name"]: text[m.start() : end].rstrip() + "\n" for m, end in zip(marks, ends, strict=True)}


def write_page(report: Mapping[str, Any], page: Path = PAGE, revision: str | None = None) -> Path:
    """Rewrite `page` with this report's CPU class section replaced, the other classes' kept."""
    kept = sections(page.read_text()) if page.exists() else {}
    kept[report["precision"]["cpu_class"]] = section(report, revision or commit(), time.strftime("%Y-%m-%d"))
    body = "\n".join(kept[name] for name in sorted(kept))
    write_text(page, HEADER + "\n" + body)
    return page
