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
# # Policy classes: does averaging explain the harm?
#
# The paper reads its two regimes through one property of behaviour cloning: it averages its
# demonstrations, so zero-mean wobble washes out and a systematic wrong action does not. It tests one
# policy class. A generative policy does not average: it may learn the early-release demos' open
# command as a mode and sample it in a share of its rollouts, or ignore it. This page puts the
# default learner (chunked behaviour cloning) beside `policy=diffusion`, a flow-matching action-chunk
# policy on the same observation and chunk (`conf/policy/diffusion.yaml`; its validation as an
# instrument: `docs/decisions.md`, "A generative learner"). `make policy-class` runs both without
# curation on early release alone (the structural regime's defect) and on action noise at six rates,
# and the paper grid under `policy=diffusion`.
#
# Two measures come from the evaluation rollouts themselves (`study.evaluate.signature`), not from
# the policy class:
#
# * **release signature**: the share of episodes that command the fingers open while carrying the
#   block (held, lifted, away from the goal);
# * **carry command**: the mean executed gripper command over the carry steps (1 closed, 0 open), the
#   averaged command of a regression policy;
# * **release-region command**: the same mean over only the carry steps in the band where the
#   early-release demos open (`defects.release_x` +- `release_jitter`), where averaging would show.

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import matplotlib.pyplot as plt
import seaborn as sns
from IPython.display import Markdown, display

from study import report
from study.report import policy_class as pc
from study.report import robustness as rb

sns.set_theme(style="whitegrid", context="notebook")
OUTPUTS = report.resolve_outputs(OUTPUTS)
results = report.load_results(OUTPUTS, variant=None)
jobs = pc.class_jobs(results)
dose = pc.class_dose(jobs)
mechanism = pc.mechanism_table(jobs)
labels = pc.policy_classes()
display(Markdown(pc.class_note(jobs, pc.class_missing(jobs))))

# %% [markdown]
# ## Success against contamination, per class
# Mean success over training seeds on the large evaluation set without curation, with its 95%
# bootstrap CI ({numref}`fig-policy-class-dose`).

# %%
fig, panels = report.panel_grid(list(pc.CLASS_REGIMES), "no policy-class jobs in this sweep", (4.5, 3.3), 2)
for ax, regime in panels:
    for policy, part in dose[dose["regime"] == regime].groupby("policy_class", sort=False):
        ax.plot(part["contamination"], part["success"], marker="o", label=labels[policy])
        ax.fill_between(part["contamination"], part["ci_low"], part["ci_high"], alpha=0.2)
    ax.set(title=regime.replace("_", " "), xlabel="contamination", ylabel="success (%)", ylim=(0, 100))
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="lower left")
    else:  # a regime this sweep has no jobs for: a note, not an empty legend
        report.note_figure(ax, f"no {regime.replace('_', ' ')} jobs in this sweep")
fig.tight_layout()
report.figure(fig, OUTPUTS, "policy_class_dose")

# %% [markdown]
# :::{glue:figure} policy_class_dose
# :name: fig-policy-class-dose
#
# Success without curation of each policy class against the share of the pool the defect
# contaminates; bands: 95% bootstrap CI over training seeds.
# :::

# %% [markdown]
# ## The mechanism in the rollouts
# The release-signature share, the carry command and the release-region command against the
# early-release share, per class ({numref}`fig-policy-class-signature`). Under averaging, a
# regression policy's command sags toward open as the rate grows; a policy that samples modes shows
# the release in more episodes.

# %%
structural = mechanism[mechanism["regime"] == pc.STRUCTURAL_DEFECT]
measures = [
    ("release_signature_share", "episodes with the signature (%)", (0, 100)),
    ("carry_gripper_command", "mean carry command (1 = closed)", (0, 1.05)),
    ("release_region_command", "command in the release band", (0, 1.05)),
]
fig, axes = plt.subplots(1, 3, figsize=(13, 3.3))  # two scales: no shared y axis
for ax, (column, ylabel, ylim) in zip(axes, measures, strict=True):
    for policy, part in structural.groupby("policy_class", sort=False):
        ax.plot(part["contamination"], part[column], marker="o", label=labels[policy])
        ax.fill_between(part["contamination"], part[f"{column}_low"], part[f"{column}_high"], alpha=0.2)
    if column == "release_signature_share":  # the releasing demos' own share, for the ratio below
        ax.plot([0, 0.6], [0, 60], ls="--", color="0.5", label="early-release demos in the pool")
    if column == "release_region_command":
        ax.axhline(pc.release_threshold(), ls=":", color="0.3", label="release threshold")
    ax.set(xlabel="early-release contamination", ylabel=ylabel, ylim=ylim)
    if structural.empty:
        report.note_figure(ax, "no policy-class jobs in this sweep")
    else:
        ax.legend(fontsize=8, loc="best")
fig.tight_layout()
report.figure(fig, OUTPUTS, "policy_class_signature")

# %% [markdown]
# :::{glue:figure} policy_class_signature
# :name: fig-policy-class-signature
#
# Left: the share of evaluation episodes that open the gripper while carrying (dashed: the pool's
# share of early-release demos); middle: the mean executed gripper command over the carry; right:
# the same over the carry steps in the early-release band (dotted: the closure under which the
# fingers let go); per policy class, against the early-release share of the pool (0: the clean
# anchor); bands: 95% bootstrap CI over training seeds.
# :::

# %% [markdown]
# ## Does averaging explain what is seen?
# The rule is fixed in `study.report.policy_class.averaging_verdict` before any sweep: a class
# averages if its carry command sags by more than 0.05 while its success falls by more than
# 5 points; it samples the release as a mode if its signature share rises by more than 5 points
# (each with its whole 95% CI, paired by seed against the clean anchor), at 40% early release, the
# paper's rate.

# %%
for sentence in pc.averaging_verdict(jobs, 0.4):
    display(Markdown(f"- {sentence}"))

# %% [markdown]
# **Read after the sweep, not part of the rule above**: the rule's carry command is a mean over the
# whole carry, which a release in its last steps barely moves. Two measures tell the mechanisms
# apart instead: the share of rollouts with the signature per share of early-release demos in the
# pool (95% CI from the share's), and the command in the early-release band itself, where the
# releasing and the clean demos disagree. A mean over rollouts cannot by itself tell one averaged
# command from a mix of sampled open and closed ones, so the band command is read beside the
# signature's shape, not alone.

# %%
for sentence in pc.signature_per_demo(mechanism) + pc.release_region_reading(mechanism):
    display(Markdown(f"- {sentence}"))

# %%
report.table(
    mechanism.set_index(["regime", "policy_class", "contamination"]).round(3),
    "tab-policy-class-mechanism",
    "Release-signature share (%), carry command and release-region command per class, regime and"
    " contamination",
)

# %% [markdown]
# ## The claims under each class
# The paper grid at the same seeds under each policy class, each judged on its own jobs
# ({numref}`tab-policy-class-claims`). Detection does not depend on the policy, so C1-C4 and C10
# move only with the seeds; the downstream claims C5-C9 are where a class can differ. A class
# without a column has not run its grid in this sweep (`make sweep`, `make policy-class`).

# %%
claims_map = rb.claims_map(results)
columns = [c for c in (rb.DEFAULT_VARIANT, pc.GENERATIVE) if c in claims_map]
claims_map = claims_map[columns].rename(columns={rb.DEFAULT_VARIANT: labels[next(iter(labels))]})
display(
    report.table(
        claims_map.rename_axis("claim"),
        "tab-policy-class-claims",
        "Each claim's verdict under each policy class (seeds in brackets)",
    )
)
display(Markdown(rb.claims_map_sentence(claims_map)))
