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
# # The instrument: is the downstream judge trustworthy?
#
# Every downstream number in this paper is the success of a behaviour-cloning policy. Before a
# difference between two curations can mean anything, the policy trained on *clean* demos must
# be stable across training seeds, and the evaluation precise enough to see a few points. This
# page reads the instrument check (`make validate`, i.e. `python -m study.validate`), which trains,
# for each gripper model and learner option, policies on N clean demos over many seeds, and on
# pools where one injector alone contaminates 40% of the demos. It never trains anything itself.
#
# * **sd (seeds)**: the sample sd of success over training seeds, in points;
# * **sd (binomial)**: the evaluation's own noise for one seed, sqrt(p (1 - p) / episodes);
# * **failure modes**: the share of evaluation episodes that never grasp the block, drop it during
#   the carry, still hold it at the end, or set it down off the goal (`study.evaluate.outcomes`);
# * **effect**: a contaminated pool's success minus the clean success of the same seed, averaged.

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import matplotlib.pyplot as plt
import seaborn as sns
from IPython.display import Markdown, display

from study import report
from study.report import validation as val

sns.set_theme(style="whitegrid", context="notebook")
OUTPUTS = report.resolve_outputs(OUTPUTS)
check = val.load_validation(OUTPUTS)
SIM, POLICY = val.default_option()
display(Markdown(val.validation_note(check)))
display(Markdown(f"The default instrument (conf/config.yaml): `sim={SIM}`, `policy={POLICY}`."))

# %% [markdown]
# ## The bar
# What the check asks of the default instrument, from `study.validate.summary`.

# %%
display(
    Markdown(
        f"- clean success: between-seed sd <= **{val.SD_BAR:g}** points, mean in "
        f"**[{val.MEAN_RANGE[0]:g}, {val.MEAN_RANGE[1]:g}]%**\n"
        f"- the scripted expert: >= **{val.EXPERT_BAR:.0%}** under every gripper model"
    )
)

# %% [markdown]
# ## The scripted expert under each gripper model

# %%
check.expert if not check.expert.empty else display(Markdown("_No expert table saved._"))

# %% [markdown]
# ## Clean demos: success over training seeds, and how the failures end (all in %)

# %%
clean = val.clean_rows(check.table) if not check.empty else None
clean.round(1) if clean is not None else display(Markdown("_No clean jobs to show._"))

# %% [markdown]
# ## One injector alone on 40% of the pool
# Success without curation, and its difference to the clean success of the same seeds (points).

# %%
effects = val.effect_rows(check.table) if not check.empty else None
effects.round(1) if effects is not None else display(Markdown("_No contaminated jobs to show._"))

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
if check.empty:
    for ax in axes:
        report.note_figure(ax, "no instrument check saved")
else:
    jobs = check.jobs.assign(
        option=check.jobs["sim"] + " / " + check.jobs["policy"],
        success=100 * check.jobs["success_rate_large"],
    )
    clean_jobs = jobs[jobs["condition"] == "clean"]
    sns.stripplot(data=clean_jobs, x="success", y="option", ax=axes[0], alpha=0.6, jitter=0.15)
    sns.pointplot(
        data=clean_jobs, x="success", y="option", ax=axes[0], errorbar="sd", color="k", linestyle="none"
    )
    axes[0].axvspan(*val.MEAN_RANGE, color="tab:green", alpha=0.08)
    axes[0].set(
        xlabel="clean success (%), each dot a training seed; bar: mean ± sd", ylabel="", xlim=(0, 100)
    )
    eff = check.table[check.table["condition"] != "clean"].assign(
        option=lambda t: t["sim"] + " / " + t["policy"]
    )
    if eff.empty:
        report.note_figure(axes[1], "no contaminated jobs")
    else:
        for k, (option, part) in enumerate(eff.groupby("option", sort=False)):
            y = range(len(part))
            axes[1].errorbar(
                part["effect"], [v + 0.12 * k for v in y], xerr=part["effect_se"], fmt="o", label=option
            )
        axes[1].set_yticks(range(len(part)), part["condition"])
        axes[1].axvline(0, color="0.3", lw=1)
        axes[1].set(xlabel="effect of 40% contamination (points vs clean, ± se)")
        axes[1].legend(fontsize=8, loc="best")
fig.tight_layout()
report.figure(fig, OUTPUTS, "instrument")

# %% [markdown]
# :::{glue:figure} instrument
# :name: fig-instrument
#
# The instrument check: clean-demo success per gripper model and learner over training seeds (left),
# and the effect of 40% contamination of each injector alone under the default (right).
# :::

# %% [markdown]
# ## What the check says, in words
# Computed from the tables above for the default instrument; never typed.

# %%
sentences = val.validation_sentences(check, SIM, POLICY)
display(
    Markdown("\n".join(f"- {s}" for s in sentences) if sentences else "_Nothing to say: no check saved._")
)

# %% [markdown]
# ## This sweep's own jobs: the protocol's episodes beside the large evaluation
# Every job evaluates the paper's episodes and a larger set from the same stream
# (`success_rate_large` in result.json); seed means in %, with the failure shares of the large set.

# %%
results = report.load_results(OUTPUTS)
large = val.large_eval_table(results)
large.round(1) if not large.empty else display(Markdown("_This sweep's jobs carry no large evaluation._"))
