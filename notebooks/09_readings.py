# ---
# jupyter:
#   jupytext:
#     cell_metadata_filter: tags,-all
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
# ---

# %% [markdown]
# # Readings: is a claim lost in the paper, or in our reading of it?
#
# The paper leaves many choices open: which action columns entropy averages, which speed profile
# smoothness reads, what "trajectory length" and "aggregate behavior" mean, the features of kNN and
# the isolation forest, how the ensemble combines its members, how noise is injected. Each is an
# option here (`conf/reading/`, `study/fit/space.py`), and a **reading** is one value for each:
#
# - `ours`: the study's own choices, made for physical sense and never fitted (the default);
# - `author_code`: the definitions of the seed paper's public code, less its label reads;
# - `paper_fit`: **fitted** by `python -m study.fit` to the paper's detection Tables I-II only, on
#   seeds kept apart (1000..1004), by exhaustive search; judged here on the study's seeds 0..9.
#   It never saw a downstream number, so its downstream claims (C5-C9) are predictions.

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
from IPython.display import Markdown, display

from study import report
from study.report import readings as rd
from study.report import robustness as rb

OUTPUTS = report.resolve_outputs(OUTPUTS)
fit = rd.fit_outputs(OUTPUTS)
if fit is None:
    display(Markdown(f"**No fit in `{OUTPUTS}`**: run `make fit` (or `python -m study.fit`) first."))

# %% [markdown]
# ## Tables I-II beside each reading, entry by entry
# Held-out mean ± sd over seeds, the residual (ours minus the paper's) with its 95% bootstrap CI,
# and ✓ where the residual is within ±0.05 (the table below, once `make fit` has run).

# %%
if fit is not None:
    display(
        report.table(
            rd.entry_table(fit["residuals"]),
            "tab-readings-entries",
            "The paper's detection AUROCs beside each reading's (held-out seeds)",
        )
    )
    counts = rd.within_counts(fit["residuals"])
    display(
        Markdown(
            "Entries within ±0.05 of the paper, of 14, on held-out seeds: "
            + ", ".join(f"**{reading}** {n}" for reading, n in counts.items())
            + "."
        )
    )

# %% [markdown]
# ## What each choice moves
# Each option alone, every other choice at ours, on the fit seeds: the entries it moves most.

# %%
if fit is not None:
    display(
        report.table(
            rd.biggest_moves(fit["option_effects"]),
            "tab-readings-moves",
            "The single choices that move an entry most away from ours (fit seeds)",
            index=False,
        )
    )

# %% [markdown]
# ## What no reading reaches, and what no single reading satisfies
# An entry is **unreachable** if no option of the search space brings its fit-seed mean within
# ±0.05; two entries **conflict** if each is reachable but never under one reading.

# %%
if fit is not None:
    display(
        report.table(
            fit["unreachable"], "tab-readings-unreachable", "Entries no reading reaches", index=False
        )
    )
    display(
        report.table(
            fit["conflicts"], "tab-readings-conflicts", "Pairs no single reading satisfies", index=False
        )
    )
    display(Markdown(rd.testbed_sentence(fit)))

# %% [markdown]
# ## The claims under each reading
# The claims map's columns: the default instrument under each reading (and the instruments of
# `conf/instrument/`), each judged on its own paper-grid jobs and seeds ({numref}`tab-readings-claims`).
# A reading without a column has not run its grid in this sweep (`make readings`). A reading that
# leaves a condition and the pool as an earlier reading has them makes the same job, which
# `make readings` runs once (`python -m study.fit.shared`): the column counts it under both.

# %%
claims_map = rb.claims_map(report.load_results(OUTPUTS, variant=None), sources=rd.job_sources(OUTPUTS))
display(
    report.table(
        claims_map.rename_axis("claim"),
        "tab-readings-claims",
        "Each claim's verdict under each reading and instrument (seeds in brackets)",
    )
)
display(Markdown(rb.claims_map_sentence(claims_map)))
