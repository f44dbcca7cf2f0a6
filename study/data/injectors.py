"""The injector registry: each defect is one class declared once, with how it perturbs a run and labels it.

An injector sets its rows of the batch's `Plan` before the expert runs (`plan`) and, after the run,
says where its demo stops and what its label records (`label`). The run's mechanisms are the plan's:
an additive action offset (`offsets`), a detour replay (`detour_at`) and a held-open gripper
(`release_x`), so an injector that perturbs actions is one class and needs no edit of the run.
Plans are drawn in registration order from one generator, so the order of this module is part of
every pool's numbers. A user's injector is named in a regime by its import path,
`regime.injectors: [<module>:<Class>]`, which imports and registers it (conf/regime/<name>.yaml).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np

from study.checks import require
from study.data.demos import CLEAN, DefectLabel
from study.registries import add_declared, registered
from study.testbed import Layout, Testbed

INJECTIONS = ("closed_loop", "recorded")


@dataclass
class DefectParams:
    """Injector parameters; `conf/defects/default.yaml` gives the reason for each."""

    noise_phi: float = 0.9
    noise_sigma_translation: float = 0.002
    noise_sigma_rotation: float = 0.01
    tremor_hz: float = 6.0
    tremor_amplitude: float = 0.005
    truncation_keep: tuple[float, float] = (0.45, 0.55)
    detour_at: float = 0.5
    detour_steps: int = 6
    release_x: float = 0.05
    release_jitter: float = 0.01
    injection: str = "closed_loop"
    release_steps: int = 0

    def __post_init__(self) -> None:
        require(self.injection in INJECTIONS, "defects.injection", self.injection, " | ".join(INJECTIONS))
        require(self.release_steps >= 0, "defects.release_steps", self.release_steps, ">= 0 (0 = hold open)")
        require(0 <= self.noise_phi < 1, "defects.noise_phi", self.noise_phi, "[0, 1)")
        for key in ("noise_sigma_translation", "noise_sigma_rotation", "tremor_amplitude", "release_jitter"):
            require(getattr(self, key) >= 0, f"defects.{key}", getattr(self, key), ">= 0")
        require(self.tremor_hz > 0, "defects.tremor_hz", self.tremor_hz, "> 0")
        lo, hi = self.truncation_keep
        require(0 < lo <= hi < 1, "defects.truncation_keep", self.truncation_keep, "0 < lo <= hi < 1")
        require(0 < self.detour_at < 1, "defects.detour_at", self.detour_at, "(0, 1)")
        require(self.detour_steps >= 1, "defects.detour_steps", self.detour_steps, ">= 1")


@dataclass
class Plan:
    """Per-episode perturbations for one batched expert run."""

    offsets: np.ndarray  # (B, T, action_dim) additive action perturbation
    detour_at: np.ndarray  # (B,) carry progress that starts a detour, nan = none
    detour_steps: int
    release_x: np.ndarray  # (B,) x the carrying arm crosses when it opens the gripper, nan = none
    release_steps: int = 0  # how long it stays open; 0 = to the end

    @classmethod
    def clean(
        cls,
        batch: int,
        horizon: int,
        action_dim: int,
        detour_steps: int = 1,
        release_steps: int = 0,
    ) -> Plan:
        nan = np.full(batch, np.nan)
        return cls(np.zeros((batch, horizon, action_dim)), nan, detour_steps, nan.copy(), release_steps)


@dataclass(frozen=True)
class RunRecord:
    """What the run recorded of one perturbed demo, for its label."""

    length: int  # its recorded length (the horizon, or just after its success)
    detour_step: int  # the step its detour began, -1 none
    release_step: int  # the step its gripper opened, -1 none
    record: dict[str, float]  # what `plan` recorded of its draw


class Injector(Protocol):
    name: ClassVar[str]
    after_run: ClassVar[bool]  # acts on a finished clean run (a cut): its run must succeed as a clean one

    def plan(
        self, rows: np.ndarray, params: DefectParams, testbed: Testbed, rng: np.random.Generator, plan: Plan
    ) -> list[dict[str, float]]:
        """Set `plan` for the episodes `rows`; one record of the draw per row."""
        ...

    def label(
        self, run: RunRecord, params: DefectParams, rng: np.random.Generator
    ) -> tuple[int, DefectLabel]:
        """(the step the demo stops at, its label); `rng` is the pool's stream for after-run draws."""
        ...


_REGISTRY: dict[str, Injector] = {}


def register_injector(cls: type) -> type:
    """Class decorator: register one instance of the injector under the `name` its class declares."""
    if getattr(cls, "name", None) == CLEAN:
        raise TypeError(f"{cls.__name__}: {CLEAN!r} names the demos no injector touched; choose another name")
    for method in ("plan", "label"):
        if not callable(getattr(cls, method, None)):
            raise TypeError(f"{cls.__name__}: an injector defines {method}() (study.data.injectors.Injector)")
    add_declared(_REGISTRY, cls, cls(), "injector")
    return cls


def registered_injectors() -> tuple[Injector, ...]:
    """Every registered injector, in registration order (the order plans are drawn in)."""
    return tuple(_REGISTRY.values())


def injector_name(entry: str) -> str:
    """A regime's entry as an injector's name: a registered name, or `<module>:<Class>` imported."""
    if entry in _REGISTRY:
        return entry
    if ":" in entry:
        cls = registered(
            entry,
            "regime.injectors entry",
            lambda c: type(_REGISTRY.get(getattr(c, "name", None))) is c,
            "decorate its class with @study.data.injectors.register_injector",
        )
        return cls.name
    raise ValueError(
        f"regime.injectors has unknown injector {entry!r}; known: {', '.join(_REGISTRY)} "
        "(or <module>:<Class> for an injector of your own)"
    )


def whole_demo(name: str, run: RunRecord) -> tuple[int, DefectLabel]:
    """A perturbation of every step: the demo keeps its length and is defective throughout."""
    return run.length, DefectLabel(name, 0, run.length, run.record)


def ar1(rng: np.random.Generator, horizon: int, params: DefectParams, layout: Layout) -> np.ndarray:
    """(T, motion columns) stationary AR(1) noise: x_t = phi x_{t-1} + sqrt(1 - phi^2) sigma e_t."""
    n_rotation = 0 if layout.rotation is None else layout.rotation.stop - layout.rotation.start
    n_translation = layout.translation.stop - layout.translation.start
    sigma = np.concatenate(
        [
            np.full(n_translation, params.noise_sigma_translation / layout.translation_unit),
            np.full(n_rotation, params.noise_sigma_rotation),
        ]
    )
    phi = params.noise_phi
    eps = rng.normal(size=(horizon, len(sigma))) * sigma
    out = np.empty_like(eps)
    out[0] = eps[0]
    for t in range(1, horizon):
        out[t] = phi * out[t - 1] + np.sqrt(1 - phi**2) * eps[t]
    return out


@register_injector
class ActionNoise:
    """Correlated noise on every motion command: a shaky hand (metres and radians per step)."""

    name: ClassVar[str] = "action_noise"
    after_run: ClassVar[bool] = False

    def plan(self, rows, params, testbed, rng, plan) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
        layout = testbed.layout
        for b in rows:
            plan.offsets[b, :, layout.motion] = ar1(rng, testbed.horizon, params, layout)
        return [{"phi": params.noise_phi, "sigma_translation": params.noise_sigma_translation} for _ in rows]

    def label(self, run: RunRecord, params: Any, rng: np.random.Generator) -> tuple[int, DefectLabel]:
        return whole_demo(self.name, run)


@register_injector
class Tremor:
    """A sinusoidal oscillation of the end effector along one random direction."""

    name: ClassVar[str] = "tremor"
    after_run: ClassVar[bool] = False

    def plan(self, rows, params, testbed, rng, plan) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
        layout, records = testbed.layout, []
        for b in rows:
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
            phase = rng.uniform(0, 2 * np.pi)
            wave = np.sin(2 * np.pi * params.tremor_hz * testbed.dt * np.arange(testbed.horizon) + phase)
            offsets = params.tremor_amplitude * wave[:, None] * direction / layout.translation_unit
            plan.offsets[b, :, layout.translation] = offsets
            records.append({"hz": params.tremor_hz, "amplitude": params.tremor_amplitude, "phase": phase})
        return records

    def label(self, run: RunRecord, params: Any, rng: np.random.Generator) -> tuple[int, DefectLabel]:
        return whole_demo(self.name, run)


@register_injector
class Truncation:
    """A clean demo cut to a share of its own length (`truncation_keep`)."""

    name: ClassVar[str] = "truncation"
    after_run: ClassVar[bool] = True

    def plan(self, rows, params, testbed, rng, plan) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
        return [{} for _ in rows]

    def label(self, run: RunRecord, params: Any, rng: np.random.Generator) -> tuple[int, DefectLabel]:
        lo, hi = params.truncation_keep
        stop = int(round(run.length * rng.uniform(lo, hi)))
        return stop, DefectLabel(self.name, stop, run.length, {"keep": stop / run.length})


@register_injector
class Detour:
    """The carry's last moves replayed backwards from a point of the carry (`detour_at`), then resumed."""

    name: ClassVar[str] = "detour"
    after_run: ClassVar[bool] = False

    def plan(self, rows, params, testbed, rng, plan) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
        plan.detour_at[rows] = params.detour_at
        return [{"at_progress": params.detour_at, "steps": float(params.detour_steps)} for _ in rows]

    def label(self, run: RunRecord, params: Any, rng: np.random.Generator) -> tuple[int, DefectLabel]:
        start = run.detour_step
        return run.length, DefectLabel(self.name, start, start + params.detour_steps, run.record)


@register_injector
class EarlyRelease:
    """The gripper opens during the carry, at the same point for every such demo (`release_x`)."""

    name: ClassVar[str] = "early_release"
    after_run: ClassVar[bool] = False

    def plan(self, rows, params, testbed, rng, plan) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
        records = []
        for b in rows:
            at = params.release_x + rng.uniform(-params.release_jitter, params.release_jitter)
            plan.release_x[b] = at
            records.append({"at_x": float(at)})
        return records

    def label(self, run: RunRecord, params: Any, rng: np.random.Generator) -> tuple[int, DefectLabel]:
        return run.length, DefectLabel(self.name, run.release_step, run.length, run.record)
