"""Shared fixtures: small datasets built once per test session, and `compose`, the one way tests
compose a config (the study's `conf/` through Hydra's compose API, as the CLIs do)."""

from __future__ import annotations

import contextlib
import io
import logging
import os
import subprocess
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from unittest.mock import patch

import pytest
import torch
from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig

os.environ.setdefault("RERUN_ANALYTICS", "0")
# No report.html unless a test asks (report=on): executing its notebook costs a kernel start per audit.
os.environ.setdefault("DEMO_AUDIT_REPORT", "off")


# One torch thread, as every job runs: on a shared machine more threads than free cores make each
# training step many times slower, not faster.
torch.set_num_threads(1)

from study.audit.config import register as register_audit  # noqa: E402
from study.data.defects import DefectParams, RegimeConfig, make_dataset  # noqa: E402
from study.data.demos import Dataset  # noqa: E402
from study.pipeline.config import CONF, PROJECT_ROOT  # noqa: E402
from study.pipeline.config import register as register_study  # noqa: E402
from study.sim.env import SimConfig  # noqa: E402
from study.testbed import NumpyTestbed  # noqa: E402

SUBTLE = RegimeConfig("subtle", ["action_noise", "tremor", "truncation", "detour"], 0.4)
STRUCTURAL = RegimeConfig("structural", ["early_release"], 0.4)


# A CLI's environment: no analytics, Hydra's short errors (as a user sees them), the project importable.
ENV = os.environ | {"RERUN_ANALYTICS": "0", "HYDRA_FULL_ERROR": "0", "PYTHONPATH": str(PROJECT_ROOT)}


def cli(
    module: str, *args: str, cwd: Path = PROJECT_ROOT, env: Mapping[str, str] = ENV, timeout: float = 600
) -> subprocess.CompletedProcess[str]:
    """`python -m <module> <args>` as a user types it, in a fresh process, its output captured."""
    command = [sys.executable, "-m", module, *args]
    return subprocess.run(command, cwd=cwd, env=dict(env), capture_output=True, text=True, timeout=timeout)


@dataclass(frozen=True)
class Ran:
    """What a CLI left: its exit status and output (the fields of `subprocess.CompletedProcess`)."""

    returncode: int
    stdout: str
    stderr: str


def run_main(main: Callable[[], Any], *args: str, capture: pytest.CaptureFixture[str]) -> Ran:
    """A Hydra app's `main` (`study.pipeline.run.main`, ...) run in this process on the arguments
    `python -m ... <args>` takes: a fresh Hydra, a `SystemExit` turned into the exit status and its
    message into stderr, as the interpreter does. For configs rejected before any work, where a
    fresh process would spend its time importing torch (several seconds a call), not checking."""
    capture.readouterr()
    code, message = _hydra_main(main, args)
    out = capture.readouterr()
    return Ran(code, out.out, out.err + message)


def run_captured(main: Callable[[], Any], *args: str) -> Ran:
    """`run_main` for a fixture wider than one test (no `capsys` there): the output is caught by
    redirecting `sys.stdout` and `sys.stderr`, where Hydra's logging and the progress bars write."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code, message = _hydra_main(main, args)
    return Ran(code, out.getvalue(), err.getvalue() + message)


def _hydra_main(main: Callable[[], Any], args: Sequence[str]) -> tuple[int, str]:
    """(exit status, the message a `SystemExit` carries, with its newline) of `main` on `args`."""
    GlobalHydra.instance().clear()
    handlers = logging.getLogger().handlers[:]  # Hydra configures logging on the current streams
    code, message = 0, ""
    with (
        patch.object(sys, "argv", [main.__module__, *args]),
        patch.dict(os.environ, {"HYDRA_FULL_ERROR": "0"}),
    ):
        try:
            main()
        except SystemExit as done:
            code, message = (
                (done.code, "")
                if isinstance(done.code, int)
                else (int(done.code is not None), str(done.code or ""))
            )
        finally:
            GlobalHydra.instance().clear()
            logging.getLogger().handlers[:] = handlers
    return code, (message + "\n" if message else "")


# The slowest modules, slowest first, from a full run's `--junitxml` times (2026-12-18, AMD EPYC, two
# workers): `make test` runs `--dist loadscope --no-loadscope-reorder`, which hands each worker the
# next module in collection order, so these start first and the run does not end on one worker
# alone in a long module (longest-first scheduling). A module not named here runs after them.
SLOWEST_MODULES = (
    "test_notebooks",  # ~420 s: the smoke sweeps, the fit and the book (its module-scoped fixtures)
    "test_seams",  # the CLI through a toy of each axis: a batched sweep, a multirun, three jobs
    "test_audit_report",  # kernels and headless Chromium
    "test_jigsaws",  # the miniature sweep: 6 audits
    "test_validate",  # a sweep of the batched launcher
    "test_orphans",  # a sweep killed and waited for
    "test_api",
    "test_run",
    "test_batched",
    "test_bad_inputs",
    "test_layout",
    "test_audit",
    "test_launcher",
    "test_own_metric",
    "test_readings",
    "test_policy",
    "test_fetch",
    "test_metrics",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The modules of `SLOWEST_MODULES` first, in its order; each module's tests in their own order."""
    rank = {name: i for i, name in enumerate(SLOWEST_MODULES)}
    items.sort(key=lambda item: rank.get(item.path.stem, len(rank)))


# What each top config needs in Hydra's ConfigStore (its schema, group options) and OmegaConf's resolvers.
REGISTER = {"config": register_study, "audit": register_audit}


def compose_config(*overrides: str, config_name: str = "config", hydra: bool = False) -> DictConfig:
    """`conf/<config_name>.yaml` with `overrides`, as `python -m study.run` (or study.audit) composes it;
    `hydra=True` keeps the `hydra` node (run and sweep dirs, launcher, sweeper params)."""
    REGISTER[config_name]()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return hydra_compose(config_name, overrides=list(overrides), return_hydra_config=hydra)


@pytest.fixture(scope="session")
def compose() -> Callable[..., DictConfig]:
    """`compose(*overrides, config_name="config", hydra=False)`: see `compose_config`."""
    return compose_config


@pytest.fixture(scope="session")
def subtle_pool() -> Dataset:
    return make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 200, seed=3)


@pytest.fixture(scope="session")
def structural_pool() -> Dataset:
    return make_dataset(STRUCTURAL, DefectParams(), NumpyTestbed(SimConfig()), 200, seed=3)


@pytest.fixture
def one_torch_thread():
    """Torch on one thread, as every job runs (`threads: 1`): tiny models are ~10x slower on two."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
