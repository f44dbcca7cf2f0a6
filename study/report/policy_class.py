"""The policy-class study: the default behaviour-cloning learner beside `policy=diffusion`.

The paper explains its two regimes by averaging: behaviour cloning averages its demonstrations,
so zero-mean wobble washes out and the early-release demos' open command only drags the mean.
A generative policy does not average; it may sample the release as a mode. `make policy-class`
(`conf/experiment/policy_class.yaml`) runs both classes without curation on early release alone
(the structural regime's defect) and on action noise at six contamination rates, with the clean
anchor, and the paper grid under `policy=diffusion` for the claims map. This module reads them:

- the dose curve of each class (`study.report.dose.dose_table`, per class);
- the mechanism measured on the rollouts (`study.evaluate.signature`): the share of evaluation
  episodes that open the gripper while carrying (the release signature), the mean gripper
  command over the carry and over its early-release band, against the contamination rate;
- a sentence on whether averaging explains what is seen, by the rule of `averaging_verdict`.

Computed from saved results with the seed bootstrap of the other pages; nothing here trains.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pandas as pd

from study.metrics import NO_CURATION
from study.pipeline.config import composed_testbed, default_choices, experiment_grid
from study.pipeline.variant import variant_keys
from study.report.bootstrap import BOOT_SEED, N_BOOT, mean_ci, paired_change
from study.report.claims import MIN_EFFECT
from study.report.dose import ANCHOR, contamination_of, dose_table
from study.report.results import success_column

GENERATIVE = "diffusion"  # conf/policy/diffusion.yaml
STRUCTURAL_DEFECT = "early_release"  # the structural regime's one injector (conf/regime/structural.yaml)
CLASS_REGIMES = (STRUCTURAL_DEFECT, "action_noise")
MECHANISM = ("release_signature_share", "carry_gripper_command", "release_region_command")
EXPERIMENT = "policy_class"
MIN_SAG = 0.05  # a carry command that "sags": down by more than a twentieth of its [0, 1] range
# a share that "rises": up by more than the claims' clear effect (MIN_EFFECT points), CI and all


@cache
def release_threshold() -> float:
    """The closure under which the default testbed's fingers let go (what the signature counts)."""
    threshold = composed_testbed().release_threshold
    if threshold is None:
        raise ValueError("the default testbed declares no release threshold: the policy-class page needs one")
    return threshold


def policy_classes() -> dict[str, str]:
    """conf/policy option -> its label: the default learner (behaviour cloning) and the generative one."""
    return {default_choices()["policy"]: "behaviour cloning", GENERATIVE: "flow matching (diffusion)"}


def class_jobs(results: pd.DataFrame) -> pd.DataFrame:
    """Full no-curation jobs of the study's regimes and the clean anchor, of either policy class, that
    vary nothing but the contamination and the policy; with `policy_class` (the conf/policy option)
    and `contamination` columns. `results` is every variant (`load_results(..., variant=None)`)."""
    classes = policy_classes()
    default = next(iter(classes))
    pure = results["variant"].fillna("").map(lambda v: variant_keys(v) <= {"regime.contamination", "policy"})
    policy = results["policy"].fillna(default) if "policy" in results else pd.Series(default, results.index)
    full = results["stage"].fillna("full") == "full" if "stage" in results else True
    wanted = results["regime"].isin((*CLASS_REGIMES, ANCHOR)) & (results["metric"] == NO_CURATION)
    jobs = results[pure & wanted & full & policy.isin(classes)].assign(policy_class=policy)
    return jobs.assign(contamination=contamination_of(jobs)).reset_index(drop=True)


def class_missing(jobs: pd.DataFrame) -> pd.DataFrame:
    """(policy_class, regime, contamination, seed) of `make policy-class`'s dose part with no finished job."""
    grid = experiment_grid(EXPERIMENT)
    have = set(
        zip(jobs["policy_class"], jobs["regime"], jobs["contamination"].round(6), jobs["seed"], strict=True)
    )
    wanted = []
    for policy in grid["policy"]:
        for seed in map(int, grid["seed"]):
            wanted.append((policy, ANCHOR, 0.0, seed))
            wanted += [
                (policy, r, round(float(c), 6), seed)
                for r in grid["regime"]
                for c in grid["regime.contamination"]
            ]
    rows = [w for w in wanted if w not in have]
    return pd.DataFrame(rows, columns=["policy_class", "regime", "contamination", "seed"])


def class_dose(jobs: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """`dose_table` of each class's jobs, stacked, with a `policy_class` column."""
    parts = [
        dose_table(part, n_boot, seed).assign(policy_class=policy)
        for policy, part in jobs.groupby("policy_class", sort=False)
    ]
    columns = ["policy_class", "regime", "metric", "contamination", "success", "ci_low", "ci_high"]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=columns)


def mechanism_table(jobs: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Per (class, regime, contamination): the release-signature share in percent and the carry command,
    each its mean over seeds with a 95% bootstrap CI; the clean anchor is every curve's contamination 0."""
    anchor = jobs[jobs["regime"] == ANCHOR]
    rows = []
    for (policy, regime), own in jobs[jobs["regime"] != ANCHOR].groupby(
        ["policy_class", "regime"], sort=False
    ):
        curve = pd.concat([anchor[anchor["policy_class"] == policy], own])
        for level, part in curve.groupby("contamination"):
            row = {
                "policy_class": policy,
                "regime": regime,
                "contamination": float(level),
                "n_seeds": len(part),
            }
            for name in MECHANISM:
                scale = 100.0 if name == "release_signature_share" else 1.0
                saved = part[name] if name in part else pd.Series(dtype=float)  # older jobs lack a key
                values = scale * pd.to_numeric(saved, errors="coerce").dropna().to_numpy()
                mean, lo, hi = mean_ci(values, n_boot, seed) if len(values) else (np.nan,) * 3
                row |= {name: mean, f"{name}_low": lo, f"{name}_high": hi}
            rows.append(row)
    measures = [f"{m}{end}" for m in MECHANISM for end in ("", "_low", "_high")]
    return pd.DataFrame(rows, columns=["policy_class", "regime", "contamination", "n_seeds", *measures])


def class_change(
    jobs: pd.DataFrame, policy: str, regime: str, column: str, level: float
) -> tuple[float, ...]:
    """Mean and 95% CI over seeds of `column` at `level` minus the same seed's clean anchor, for one class."""
    own = jobs[(jobs["policy_class"] == policy) & jobs["regime"].isin((regime, ANCHOR))]
    wide = own.pivot_table(index="seed", columns="contamination", values=column, aggfunc="mean")
    return paired_change(wide, level)


def _beyond(change: tuple[float, ...], threshold: float) -> int:
    """+1 / -1 where the CI lies wholly above +threshold / below -threshold, else 0."""
    _, lo, hi = change
    return int(lo > threshold) - int(hi < -threshold)


def averaging_verdict(jobs: pd.DataFrame, level: float) -> list[str]:
    """Sentences, at contamination `level` of early release, on the rule fixed before the sweep:

    a class averages if its carry command sags with the contamination (the open command drags the
    mean: the paired change's CI below -MIN_SAG) while its success falls (CI below -MIN_EFFECT points);
    it samples the release as a mode if its release-signature share rises (CI above +MIN_EFFECT points).
    The classes are then compared on how much success early release costs each (paired by seed)."""
    classes = [c for c in policy_classes() if c in set(jobs["policy_class"])]
    if len(classes) < 2:
        return ["Only one policy class has jobs in this sweep: run `make policy-class`."]
    success = success_column(jobs)
    out = []
    for policy in classes:
        label = policy_classes()[policy]
        command = class_change(jobs, policy, STRUCTURAL_DEFECT, "carry_gripper_command", level)
        share = class_change(jobs, policy, STRUCTURAL_DEFECT, "release_signature_share", level)
        harm = class_change(jobs, policy, STRUCTURAL_DEFECT, success, level)
        if np.isnan(harm[0]):
            out.append(
                f"**{label}**: no paired jobs at contamination {level:g} and 0: the verdict waits for them."
            )
            continue
        averages = _beyond(command, MIN_SAG) < 0 and _beyond(harm, MIN_EFFECT) < 0
        samples = _beyond(tuple(100 * v for v in share), MIN_EFFECT) > 0
        out.append(
            f"**{label}** at {level:.0%} early release: success {_points(harm)}, carry command "
            f"{command[0]:+.3f} [{command[1]:+.3f}, {command[2]:+.3f}], release signature "
            f"{100 * share[0]:+.1f} points [{100 * share[1]:+.1f}, {100 * share[2]:+.1f}]: "
            + (
                "it averages (the command sags as success falls)"
                if averages
                else "no averaging sag is resolved"
            )
            + (
                f"; its release signature rises past {MIN_EFFECT:g} points, the rule's mark of a sampled mode"
                if samples
                else ""
            )
            + "."
        )
    drops = {c: class_change(jobs, c, STRUCTURAL_DEFECT, success, level) for c in classes}
    bc, gen = drops[classes[0]], drops[classes[1]]
    if np.isnan(bc[0]) or np.isnan(gen[0]):
        return out
    # not paired across classes: the two CIs must not overlap for "more" or "less"
    if gen[2] < bc[1]:
        tail = "loses more success to early release than behaviour cloning: curation matters more for it"
    elif gen[1] > bc[2]:
        tail = "loses less success to early release than behaviour cloning: curation matters less for it"
    else:
        tail = "loses as much success to early release as behaviour cloning, within the seeds' CIs"
    return [*out, f"The generative policy {tail}."]


def _estimates(mechanism: pd.DataFrame, measure: str) -> list[tuple[float, float, float, float]]:
    """(contamination, mean, CI low, CI high) of one `mechanism_table` measure, row by row."""
    columns = ["contamination", measure, f"{measure}_low", f"{measure}_high"]
    return [tuple(map(float, row)) for row in mechanism[columns].itertuples(index=False)]


def signature_per_demo(mechanism: pd.DataFrame) -> list[str]:
    """Per class, read after the sweep (not part of `averaging_verdict`'s fixed rule): the share of
    rollouts with the release signature per share of early-release demos in the pool, at each rate.

    A policy that samples its demonstrations' modes releases in at most about the releasing demos'
    share of rollouts (a ratio up to 1); one that averages them releases in none while the mean command
    stays above the release threshold and in nearly all once it crosses it, so its ratio runs from
    near 0 to above 1."""
    rows = mechanism[(mechanism["regime"] == STRUCTURAL_DEFECT) & (mechanism["contamination"] > 0)]
    out = []
    for policy, part in rows.groupby("policy_class", sort=False):
        ratios = {
            c: (r / (100 * c), lo / (100 * c), hi / (100 * c))
            for c, r, lo, hi in _estimates(part, "release_signature_share")
        }
        listed = ", ".join(f"{r:.2f} [{lo:.2f}, {hi:.2f}] at {c:.0%}" for c, (r, lo, hi) in ratios.items())
        above = [c for c, (_, lo, _) in ratios.items() if lo > 1]
        if above:
            shape = (
                f"above 1 from {min(above):.0%}: more rollouts release than the pool holds releasing demos,"
                " which sampling its demonstrations' modes alone would not give and an averaged command past"
                " the release threshold does"
            )
        elif all(hi < 1 for _, _, hi in ratios.values()):
            shape = (
                "below 1 at every rate: at most the releasing demos' share, as sampling their mode would give"
            )
        else:
            shape = "not resolved from 1 at every rate"
        out.append(
            f"**{policy_classes()[policy]}**: signature share per early-release share {listed}; {shape}."
        )
    return out


def release_region_reading(mechanism: pd.DataFrame) -> list[str]:
    """Per class, read after the sweep (not part of `averaging_verdict`'s rule): the mean gripper
    command in the early-release band at each rate, and whether it stays above the release threshold.

    Averaging predicts a command there that falls with the releasing demos' share and releases once it
    crosses the threshold; a sampler keeps a closed command in the rollouts that do not release."""
    rows = mechanism[mechanism["regime"] == STRUCTURAL_DEFECT].dropna(subset=["release_region_command"])
    out = []
    for policy, part in rows.groupby("policy_class", sort=False):
        listed = ", ".join(
            f"{m:.2f} [{lo:.2f}, {hi:.2f}] at {c:.0%}"
            for c, m, lo, hi in _estimates(part, "release_region_command")
        )
        threshold = release_threshold()
        below = part.loc[part["release_region_command_high"] < threshold, "contamination"]
        where = (
            f"below the release threshold ({threshold:g}), CI and all, from {below.min():.0%}"
            if len(below)
            else f"not below the release threshold ({threshold:g}) at any rate"
        )
        out.append(f"**{policy_classes()[policy]}**: command in the early-release band {listed}; {where}.")
    return out


def _points(change: tuple[float, ...]) -> str:
    return f"{change[0]:+.1f} points [{change[1]:+.1f}, {change[2]:+.1f}]"


def class_note(jobs: pd.DataFrame, missing: pd.DataFrame) -> str:
    """What the policy-class sweep holds and what it lacks, in one paragraph."""
    if jobs.empty:
        return "**No policy-class jobs** in this sweep: run `make policy-class`."
    counts = ", ".join(f"{policy_classes()[c]} {n}" for c, n in jobs.groupby("policy_class").size().items())
    seeds = sorted(int(s) for s in jobs["seed"].dropna().unique())
    head = f"{len(jobs)} policy-class jobs finished ({counts}), seeds {seeds}."
    if missing.empty:
        return head + f" The grid of `conf/experiment/{EXPERIMENT}.yaml` is complete."
    listed = ", ".join(f"{c} {n}" for c, n in missing.groupby("policy_class").size().items())
    return head + f" **{len(missing)} job(s) of `conf/experiment/{EXPERIMENT}.yaml` missing** ({listed})."
