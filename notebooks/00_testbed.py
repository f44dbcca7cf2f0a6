# %% [markdown]
# # The testbed and the protocol
#
# This page sets the stage for the rest of the executable paper: the task
# ({numref}`tab-sim`), the defects and what they look like ({numref}`fig-testbed-demos`), and the
# sizes of this sweep ({numref}`tab-sweep`, {numref}`tab-pool-composition`). Everything on it is
# read from a finished sweep's saved files: the cached demonstration pools and the per-job results.
# Nothing is simulated or trained here.

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from study import report
from study.data import CLEAN
from study.sim import EE_POSITION, GRIPPER, GRIPPER_TARGET, OBJECT_POSITION, SimConfig

OUTPUTS, results = report.open_sweep(OUTPUTS)

# %% [markdown]
# ## The task
#
# A single simulated arm, written in NumPy, must pick up a block and bring it to a fixed target
# disc on the table. The arm is steered by seven-number actions: a small end-effector translation,
# a small rotation, and a gripper closure target. A policy does not see the block exactly; its
# eleven-number observation carries the arm's pose and gripper, a block position blurred by fresh
# Gaussian noise at every step, and the elapsed fraction of the episode. An episode counts as a
# success when the block lies inside the target disc at the end.
#
# Clean demonstrations come from a scripted controller that reads the true block position and
# moves through fixed phases (approach, grasp, lift, carry, place). Defective ones are the same
# controller with a perturbation applied while it runs, so the recorded states always follow
# from the recorded actions.

# %%
sim = SimConfig()
constants = pd.Series(
    {
        "control step dt (s)": sim.dt,
        "horizon (steps)": sim.horizon,
        "target centre (x, y) m": str(tuple(sim.goal)),
        "target radius (m)": sim.goal_radius,
        "object-position noise sd (m)": sim.obs_noise,
    },
    name="value",
).to_frame()
constants.index.name = "constant"
report.table(constants.astype(str), "tab-sim", "The simulated task's constants (`SimConfig`)")

# %% [markdown]
# ## Defects, metrics and the two scores of a metric
#
# A pool is contaminated at a fixed rate. In the **subtle** regime the defective share is split
# between four injectors: slowly drifting (autocorrelated) action noise, a fast sinusoidal tremor,
# truncation to about half the episode, and a short detour in which a piece of the carry is
# replayed backwards. In the **structural** regime the single injector opens the gripper halfway
# through the carry, so the block is dropped short of the target.
#
# Each curation metric gives every demonstration a quality score from its states and actions only;
# the defect label is kept out of its reach. A metric is then judged twice:
#
# * **detection** — AUROC of its score against the hidden clean/defective label (clean is the
#   positive class, 0.5 is chance, below 0.5 means it prefers the defective demos);
# * **downstream** — keep the best-scoring share of the pool, draw a fixed number of training demos
#   from it, train a behaviour-cloning MLP, and count successes over fresh rollouts.
#
# Two references frame the downstream number: the *oracle* keeps exactly the clean demos, *none*
# trains on the contaminated pool as it is. The sizes of this sweep are in {numref}`tab-sweep`.

# %%
sizes = pd.Series(report.run_info(OUTPUTS, results), name="this sweep").astype(str).to_frame()
sizes.index.name = "quantity"
report.table(sizes, "tab-sweep", "The sizes of this sweep, read from its results table")

# %% [markdown]
# ## What the defects look like
#
# {numref}`fig-testbed-demos` shows one demonstration of each kind, as the jobs of
# this sweep saved them beside their scores (`examples.npz`).


# %%
def pick_examples(outputs, results):
    """First demo of each label (clean, then every injector) across the pools the regimes' jobs used."""
    picks = []
    for regime in report.REGIMES:
        saved = report.job_examples(outputs, results, regime)  # what the job saved of its pool
        if saved is None:
            continue
        wanted = ([CLEAN] if not picks else []) + list(report.PAPER_REGIMES[regime])
        kinds = {label.defect: (demo, label) for demo, label in saved}
        for name in wanted:
            if name in kinds:
                picks.append((f"{name} ({regime})" if name != CLEAN else CLEAN, *kinds[name]))
    return picks


def draw_demo(axes, title, demo, label, sim):
    """Three panels for one demo; the affected span is highlighted, clipped to the recorded steps."""
    ee, obj = demo.states[:, EE_POSITION], demo.states[:, OBJECT_POSITION]
    xy = ee[:, :2]
    t = np.arange(demo.length) * sim.dt
    lo, hi = label.start, min(label.stop, demo.length)
    ax = axes[0]
    ax.add_patch(plt.Circle(sim.goal, sim.goal_radius, color="tab:green", alpha=0.2))
    ax.plot(xy[:, 0], xy[:, 1], color="0.3", lw=1)
    ax.scatter(obj[::4, 0], obj[::4, 1], s=6, color="tab:orange")
    if hi > lo:
        ax.plot(xy[lo:hi, 0], xy[lo:hi, 1], color="tab:red", lw=3, alpha=0.7)
    if label.defect == "truncation":
        ax.scatter(*xy[-1], marker="x", s=60, color="tab:red", zorder=3)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    axes[1].plot(t, ee[:, 2], label="gripper z")
    axes[1].plot(t, obj[:, 2], label="block z")
    axes[1].set_ylabel("height (m)")
    axes[2].plot(t, demo.states[:, GRIPPER], label="closure")
    axes[2].plot(t, demo.actions[:, GRIPPER_TARGET], ls="--", label="target")
    axes[2].set_ylabel("gripper")
    for ax in axes[1:]:
        ax.set_xlim(0, sim.horizon * sim.dt)
        ax.set_xlabel("time (s)")
        if label.stop > label.start:
            ax.axvspan(label.start * sim.dt, label.stop * sim.dt, color="tab:red", alpha=0.12)


examples = pick_examples(OUTPUTS, results)
if examples:
    fig, grid = plt.subplots(len(examples), 3, figsize=(12, 2.6 * len(examples)), squeeze=False)
    for row, (title, demo, label) in zip(grid, examples, strict=True):
        draw_demo(row, title, demo, label, sim)
    grid[0, 1].legend(fontsize=8, loc="upper right")
    grid[0, 2].legend(fontsize=8, loc="center right")
else:
    fig, ax = plt.subplots(figsize=(6, 2))
    report.note_figure(ax, f"no cached demo pools under {OUTPUTS}/cache/datasets")
fig.tight_layout()
report.figure(fig, OUTPUTS, "testbed_demos")

# %% [markdown]
# :::{glue:figure} testbed_demos
# :name: fig-testbed-demos
#
# One demonstration of each kind. Left: the top-down path of the gripper (line) and the block
# (dots) with the target disc. Middle: heights over time. Right: gripper closure and its commanded
# target. The shaded band (and the thick segment on the path) is the span the injector touched; for
# truncation it is the part that was cut off.
# :::

# %% [markdown]
# ## Composition of the pools
#
# How many demonstrations of each kind a pool of this sweep holds ({numref}`tab-pool-composition`).

# %%
counts = {}
for regime in report.REGIMES:
    kinds = report.pool_composition(OUTPUTS, results, regime)
    if kinds is not None:
        counts[regime] = kinds
composition = pd.DataFrame(counts).fillna(0).astype(int) if counts else pd.DataFrame()
composition.index.name = "kind"
report.table(composition, "tab-pool-composition", "Demonstrations of each kind in one pool per regime")
