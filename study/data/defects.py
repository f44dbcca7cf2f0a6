"""Defect injectors, regimes, and the contaminated dataset of one seed.

By default every defect that changes actions is executed in the simulator in
closed loop: the scripted expert keeps acting, the perturbation is applied on
top, and the recorded action is the one the arm executed, so states always
follow from actions. Truncation alone is applied after the fact (it only cuts).

Two choices the paper leaves open are options of `DefectParams`:
- `injection`: `closed_loop` (above) or `recorded`, where noise and tremor are
  added to the recorded actions of a clean run (the states stay clean: a log
  whose action channel alone is corrupted);
- `release_steps`: 0 holds the gripper open from the release point to the end;
  k > 0 opens it for k steps (a short pulse), then the expert's command resumes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from study.checks import require
from study.data.demos import CLEAN, Dataset, DefectLabel, Demo, LabelTable
from study.data.injectors import (
    DefectParams,
    Plan,
    RunRecord,
    injector_name,
    registered_injectors,
)
from study.testbed import EpisodeEnd, Testbed
from study.testbed.episode_end import record_entries

INJECTORS: tuple[str, ...] = tuple(i.name for i in registered_injectors())  # the study's own, in plan order
# The paper's two regimes: which injectors each one mixes (conf/regime/*.yaml compose them).
PAPER_REGIMES: dict[str, tuple[str, ...]] = {
    "subtle": ("action_noise", "tremor", "truncation", "detour"),
    "structural": ("early_release",),
}
MAX_CLEAN_RETRIES = 20
PAPER_CONTAMINATION = 0.4  # the paper's share of defective demos in a pool (conf/regime/*.yaml)
HORIZON_END = EpisodeEnd()  # every demo runs the horizon: the paper's and the default


@dataclass
class RegimeConfig:
    """Which injectors contaminate the pool, and how much of it."""

    name: str = "subtle"
    injectors: list[str] = field(default_factory=lambda: list(PAPER_REGIMES["subtle"]))
    contamination: float = PAPER_CONTAMINATION

    def __post_init__(self) -> None:
        require(0 <= self.contamination <= 1, "regime.contamination", self.contamination, "[0, 1]")
        self.names  # noqa: B018  (each entry known, or imported and registered, at composition)
        if self.contamination > 0 and not self.injectors:
            raise ValueError("regime.injectors is empty but regime.contamination > 0")

    @property
    def names(self) -> list[str]:
        """The injectors' registered names; a `<module>:<Class>` entry is imported here, so a worker
        process that unpickles the regime registers it before its pool is built."""
        return [injector_name(str(entry)) for entry in self.injectors]

    def n_defective(self, pool_size: int) -> int:
        return int(round(self.contamination * pool_size))


@dataclass
class ExpertRun:
    """What a batched expert run recorded, plus where perturbations fired."""

    states: np.ndarray  # (B, T, state_dim)
    observations: np.ndarray  # (B, T, obs_dim)
    actions: np.ndarray  # (B, T, action_dim)
    success: np.ndarray  # (B,)
    detour_step: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    release_step: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    first_success: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # state index; -1 never


def run_expert(testbed: Testbed, rng: np.random.Generator, plan: Plan) -> ExpertRun:
    """Run the scripted expert on B fresh episodes at once under `plan`."""
    layout, horizon = testbed.layout, testbed.horizon
    batch = plan.offsets.shape[0]
    starts = testbed.sample_starts(rng, batch)
    noise = testbed.sample_noise(rng, batch)
    env, expert = testbed.env(), testbed.expert()
    state = env.reset(starts)
    expert.reset(batch)
    states = np.empty((batch, horizon, layout.state_dim))
    obs = np.empty((batch, horizon, layout.obs_dim))
    actions = np.empty((batch, horizon, layout.action_dim))
    motion, gripper = layout.motion, layout.gripper_target
    detour_step = np.full(batch, -1)
    release_step = np.full(batch, -1)
    first_success, succeeding = np.full(batch, -1), np.zeros(batch, dtype=bool)
    rows = np.arange(batch)
    for t in range(horizon):
        states[:, t] = state.physical()
        now = env.success(state)
        record_entries(first_success, now, succeeding, t)
        succeeding = now
        obs[:, t] = env.observe(state, noise[:, t])
        action = expert.act(state) + plan.offsets[:, t]
        progress = expert.carry_progress(state)
        in_carry = expert.carrying

        start = in_carry & (detour_step < 0) & (progress >= plan.detour_at)
        detour_step[start] = t
        k = t - detour_step
        looping = (detour_step >= 0) & (k < plan.detour_steps) & (detour_step >= plan.detour_steps)
        # Replay the last `detour_steps` moves backwards, then let the expert finish.
        source = np.clip(detour_step - 1 - k, 0, None)
        action[looping, motion] = -actions[rows[looping], source[looping], motion]

        # The same point of the carry for every defective demo: a systematic error.
        opens = in_carry & (release_step < 0) & (expert.release_coordinate(state) >= plan.release_x)
        release_step[opens] = t
        held_open = (release_step >= 0) & (
            (plan.release_steps == 0) | (t - release_step < plan.release_steps)
        )
        action[held_open, gripper] = layout.gripper_open

        actions[:, t] = env.clip_action(action)
        state = env.step(state, actions[:, t])
    return ExpertRun(states, obs, actions, env.success(state), detour_step, release_step, first_success)


def make_plan(
    injector: np.ndarray, params: DefectParams, testbed: Testbed, rng: np.random.Generator
) -> tuple[Plan, list[dict[str, float]]]:
    """Perturbation plan for episodes whose injector names are given (CLEAN = none), each registered
    injector setting its rows in registration order. Noise and tremor are set in metres (and
    radians) and turned into the testbed's action units."""
    layout, batch, horizon = testbed.layout, len(injector), testbed.horizon
    plan = Plan.clean(batch, horizon, layout.action_dim, params.detour_steps, params.release_steps)
    record: list[dict[str, float]] = [{} for _ in range(batch)]
    for each in registered_injectors():
        rows = np.flatnonzero(injector == each.name)
        if len(rows):
            for b, drawn in zip(rows, each.plan(rows, params, testbed, rng, plan), strict=True):
                record[b] = drawn
    return plan, record


def assign_defects(regime: RegimeConfig, pool_size: int, rng: np.random.Generator) -> np.ndarray:
    """(pool,) injector name per episode: equal shares, random positions."""
    names, injectors = np.full(pool_size, CLEAN, dtype=object), regime.names
    chosen = rng.permutation(pool_size)[: regime.n_defective(pool_size)]
    for k, b in enumerate(chosen):
        names[b] = injectors[k % len(injectors)]
    return names


def make_dataset(
    regime: RegimeConfig,
    params: DefectParams,
    testbed: Testbed,
    pool_size: int,
    seed: int,
    end: EpisodeEnd = HORIZON_END,
) -> Dataset:
    """The contaminated pool of one (regime, seed) on a testbed;
    bit-identical for a seed. `end`: where each recorded demo stops (the horizon by default)."""
    assign_rng, plan_rng, sim_rng, cut_rng, id_rng = (
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(5)
    )
    horizon, action_dim = testbed.horizon, testbed.layout.action_dim
    if pool_size < 1:
        raise ValueError(f"pool_size={pool_size} is out of range: allowed >= 1")
    injector = assign_defects(regime, pool_size, assign_rng)
    plan, record = make_plan(injector, params, testbed, plan_rng)
    offsets = plan.offsets.copy()
    if params.injection == "recorded":
        plan.offsets[:] = 0.0  # the arm runs clean; the offsets corrupt only the recorded actions
    episodes = run_expert(testbed, sim_rng, plan)
    _rerun_failed_clean(testbed, sim_rng, injector, episodes)
    if params.injection == "recorded":
        corrupted = (episodes.actions + offsets).reshape(-1, action_dim)
        episodes.actions = testbed.env().clip_action(corrupted).reshape(episodes.actions.shape)

    ids = [f"demo-{i:04d}" for i in id_rng.permutation(pool_size)]
    lengths = end.lengths(episodes.first_success, horizon)
    demos, labels = [], {}
    by_name = {each.name: each for each in registered_injectors()}
    for b, demo_id in enumerate(ids):
        own = int(lengths[b])  # the demo's recorded length: the horizon, or just after its success
        stop, label = own, DefectLabel(CLEAN)
        name = str(injector[b])
        if name != CLEAN:
            run = RunRecord(own, int(episodes.detour_step[b]), int(episodes.release_step[b]), record[b])
            stop, label = by_name[name].label(run, params, cut_rng)
        first = int(episodes.first_success[b])
        demos.append(
            Demo(
                demo_id,
                episodes.states[b, :stop],
                episodes.observations[b, :stop],
                episodes.actions[b, :stop],
                succeeded=0 <= first < stop,
            )
        )
        labels[demo_id] = label
    demos.sort(key=lambda d: d.demo_id)
    return Dataset(tuple(demos), LabelTable(labels))


def _rerun_failed_clean(
    testbed: Testbed, rng: np.random.Generator, injector: np.ndarray, episodes: ExpertRun
) -> None:
    """A clean demo is a successful expert episode (so is one an injector cuts afterwards): redraw the
    rare failures."""
    after_run = [CLEAN, *(each.name for each in registered_injectors() if each.after_run)]
    for _ in range(MAX_CLEAN_RETRIES):
        failed = np.flatnonzero(np.isin(injector, after_run) & ~episodes.success)
        if len(failed) == 0:
            return
        clean = Plan.clean(len(failed), testbed.horizon, testbed.layout.action_dim)
        redo = run_expert(testbed, rng, clean)
        for name in ("states", "observations", "actions", "success", "first_success"):
            getattr(episodes, name)[failed] = getattr(redo, name)
    raise RuntimeError(f"the scripted expert kept failing after {MAX_CLEAN_RETRIES} redraws")
