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
# # A physics engine: the same audit on MuJoCo's Fetch pick-and-place
#
# The paper's testbed is a NumPy proxy, and so is ours by default; the robustness map found the
# structural harm hinging on how that proxy closes its gripper. Here grasp, slip and drop come from
# contact and friction: `testbed=fetch` runs the same injectors, metrics, curation, learner and
# evaluation on gymnasium-robotics' `FetchPickAndPlace-v4` (MuJoCo 3.3.7), with goals that differ per
# episode (`conf/testbed/fetch.yaml`). `make fetch` runs the instrument's clean-pool check and the
# paper grid at 10 seeds (`conf/experiment/fetch.yaml`). This page sets each number beside the
# NumPy testbed's and says which findings carry over.

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
from IPython.display import Markdown, display

from study import report
from study.report import robustness as rb
from study.report import testbeds as tb

OUTPUTS = report.resolve_outputs(OUTPUTS)
results = report.load_results(OUTPUTS, variant=None)
jobs = tb.testbed_jobs(results)
display(Markdown(tb.testbed_note(jobs)))

# %% [markdown]
# ## Is Fetch an instrument?
# The criteria the default testbed and learner were chosen by, named before any claim was read
# (`docs/decisions.md`, the instrument): clean success within [50, 90]% and a between-seed sd of at
# most 6 points at 10 seeds, on policies trained on N clean demos (`regime=clean metric=none`); the
# binomial sd of the evaluation beside it ({numref}`tab-fetch-instrument`).

# %%
report.table(
    tb.instrument_check(jobs).set_index("testbed").round(2),
    "tab-fetch-instrument",
    "Clean-pool success per testbed: mean over seeds, between-seed and binomial sd, the criteria's verdict",
)

# %% [markdown]
# ## Detection on each testbed
# AUROC mean ± sd over seeds per metric
# ({numref}`tab-fetch-auroc-subtle`, {numref}`tab-fetch-auroc-structural`).

# %%
for regime in report.REGIMES:
    display(
        report.table(
            tb.side_by_side(jobs, "auroc", regime),
            f"tab-fetch-auroc-{regime}",
            f"Detection AUROC on the {regime} regime, per testbed",
        )
    )

# %% [markdown]
# ## Downstream success on each testbed
# Success (%) of the policy trained on N kept demos, per condition
# ({numref}`tab-fetch-success-subtle`, {numref}`tab-fetch-success-structural`).

# %%
for regime in report.REGIMES:
    display(
        report.table(
            tb.side_by_side(jobs, "success", regime, digits=1),
            f"tab-fetch-success-{regime}",
            f"Success (%) on the {regime} regime, per testbed",
        )
    )

# %% [markdown]
# ## Do the defects harm the policy on each testbed?
# The oracle gap, oracle minus no curation in success, paired by seed with its 95% bootstrap CI: the
# harm the regime's defects do that removing them undoes ({numref}`tab-fetch-gap`). On NumPy the
# structural harm hinges on the gripper model; on Fetch, grasp, slip and drop come from contact.

# %%
gaps = tb.oracle_gap(jobs)
display(
    report.table(
        gaps.set_index(["regime", "testbed"]).round(1),
        "tab-fetch-gap",
        "Oracle minus no-curation success (points) per regime and testbed, 95% CI over seeds",
    )
)
for sentence in tb.gap_sentences(gaps):
    display(Markdown(f"- {sentence}"))

# %% [markdown]
# ## Which findings carry over
# The claims map's columns for the two testbeds, each judged on its own paper-grid jobs and seeds
# ({numref}`tab-fetch-claims`); a testbed without a column has no complete grid in this sweep.

# %%
claims_map = rb.claims_map(results)
claims_map = claims_map[[c for c in (rb.DEFAULT_VARIANT, tb.FETCH) if c in claims_map]]
display(
    report.table(
        claims_map.rename(columns={rb.DEFAULT_VARIANT: "numpy"}).rename_axis("claim"),
        "tab-fetch-claims",
        "Each claim's verdict per testbed (seeds in brackets)",
    )
)
display(Markdown(rb.claims_map_sentence(claims_map)))
