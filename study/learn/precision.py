"""Which floating-point format the policy's matmuls run in: bf16 where this CPU multiplies it fast.

`policy.precision` is `auto`, `fp32` or `bf16`. `auto` is decided by measurement, once per
machine: the learner's own stacked matmuls (forward and both backward products) are timed in
fp32 and in bf16 for a fraction of a second, and bf16 is chosen where it runs at least
`BF16_SPEEDUP` times faster. CPU flags alone cannot tell: AMX-BF16 Xeons and AVX512_BF16 EPYCs
(Zen 4/5) multiply bf16 several times faster than fp32, while an AVX2-only CPU converts it and
runs about 11x slower. The decision is cached per user (`cache_dir()`), keyed by the CPU's model
and flags and torch's version, so every job on a machine trains alike and no two probes run at
once (a file lock). bf16 here means mixed precision, as `torch.autocast` does it: matmul inputs
and activations in bf16, while the master weights, the loss, the gradients' accumulation into
them and the optimiser stay fp32.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import platform
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from functools import cache
from importlib import metadata
from pathlib import Path

import torch

from study.atomic import write_text

PRECISIONS = ("auto", "fp32", "bf16")
DTYPES = {"fp32": torch.float32, "bf16": torch.bfloat16}
CPUINFO = Path("/proc/cpuinfo")
BF16_SPEEDUP = 1.5  # bf16 must beat fp32 by this much: below it the casts around each matmul eat the gain
# The default learner's stacked layers (11-D observation -> 256 -> 256 -> a chunk of 10 7-D actions),
# 9 policies a stack, 512 rows a batch: the shapes a study job's training multiplies.
PROBE_WIDTHS, PROBE_STACK, PROBE_BATCH = (11, 256, 256, 70), 9, 512
PROBE_ROUNDS = 3  # interleaved rounds per dtype; the fastest counts (a busy spell slows only some)


def cpu_info(cpuinfo: Path = CPUINFO) -> dict[str, str]:
    """The first processor's `model name` and `flags` lines as Linux reports them (empty off Linux)."""
    try:
        text = cpuinfo.read_text()
    except OSError:
        return {}
    fields: dict[str, str] = {}
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key in ("model name", "flags") and key not in fields:
            fields[key] = value.strip()
    return fields


def cpu_flags(cpuinfo: Path = CPUINFO) -> set[str]:
    """The CPU feature flags Linux reports (empty where there is no /proc/cpuinfo)."""
    return set(cpu_info(cpuinfo).get("flags", "").split())


def cpu_class(flags: set[str]) -> str:
    """How this CPU multiplies bf16, by its flags: for reports only (the decision is measured)."""
    if "amx_bf16" in flags:
        return "AMX-BF16"
    if "avx512_bf16" in flags:
        return "AVX512_BF16"
    if "avx2" in flags:
        return "AVX2-only"
    return "other"


def machine_key(cpuinfo: Path = CPUINFO) -> str:
    """What the decision depends on: the CPU model and flags, the machine type and torch's version."""
    info = cpu_info(cpuinfo)
    identity = [info.get("model name", platform.processor()), info.get("flags", ""), platform.machine()]
    identity.append(metadata.version("torch"))
    return hashlib.sha256("\n".join(identity).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Probe:
    """CPU seconds of one training step's matmuls of the probe's stack, per dtype."""

    fp32_s: float
    bf16_s: float

    @property
    def speedup(self) -> float:
        return self.fp32_s / self.bf16_s


def decide(probe: Probe) -> str:
    """bf16 where it multiplies the learner's shapes at least `BF16_SPEEDUP` times faster than fp32."""
    return "bf16" if probe.speedup >= BF16_SPEEDUP else "fp32"


def stack_matmuls(widths: tuple[int, ...], k: int, batch: int, dtype: torch.dtype) -> Callable[[], None]:
    """The matmuls of one training step of a stack of k MLPs (layer widths `widths`) and nothing
    else: per layer the forward product and the weight gradient, and the input gradient for every
    layer but the first, with the transposed operands autograd hands to `bmm`."""
    acts = [torch.randn(k, batch, w).to(dtype) for w in widths]
    weights = [torch.randn(k, a, b).to(dtype) for a, b in zip(widths, widths[1:], strict=False)]

    def step() -> None:
        for i, w in enumerate(weights):
            torch.bmm(acts[i], w)  # forward
            torch.bmm(acts[i].transpose(1, 2), acts[i + 1])  # weight gradient
            if i:
                torch.bmm(acts[i + 1], w.transpose(1, 2))  # input gradient

    return step


def measure(rounds: int = PROBE_ROUNDS) -> Probe:
    """Time the probe's step in both dtypes on one thread (as every job trains), interleaved."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        steps = {name: stack_matmuls(PROBE_WIDTHS, PROBE_STACK, PROBE_BATCH, DTYPES[name]) for name in DTYPES}
        best = dict.fromkeys(DTYPES, float("inf"))
        for step in steps.values():
            step()  # warm-up: first-call allocation and kernel selection
        for _ in range(rounds):
            for name, step in steps.items():
                start = time.process_time()
                step()
                best[name] = min(best[name], time.process_time() - start)
    finally:
        torch.set_num_threads(threads)
    return Probe(fp32_s=best["fp32"], bf16_s=best["bf16"])


def cache_dir() -> Path:
    """Where per-user decisions live: `$DEMO_AUDIT_CACHE`, else `$XDG_CACHE_HOME/demo-audit`, else
    `~/.cache/demo-audit`."""
    if os.environ.get("DEMO_AUDIT_CACHE"):
        return Path(os.environ["DEMO_AUDIT_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "demo-audit"


@contextmanager
def _locked(path: Path) -> Iterator[None]:
    """An exclusive lock on `path` (created): a second process waits for the first's decision."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def decided(measure_fn: Callable[[], Probe] = measure, cache: Path | None = None) -> dict[str, object]:
    """This machine's `auto` decision, measured once and cached: {precision, speedup, ...}."""
    path = (cache or cache_dir()) / "precision.json"
    key = machine_key()
    with _locked(path.with_suffix(".lock")):
        try:
            record = json.loads(path.read_text())
            record = record if isinstance(record, dict) else {}
        except (OSError, ValueError):
            record = {}  # none yet, or unreadable: measured again and rewritten whole
        entry = record.get(key)
        if not (isinstance(entry, dict) and entry.get("precision") in DTYPES):
            probe = measure_fn()
            flags = cpu_flags()
            entry = {
                "precision": decide(probe),
                "speedup": round(probe.speedup, 3),
                **{k: round(v, 6) for k, v in asdict(probe).items()},
                "cpu": cpu_info().get("model name", platform.processor()),
                "cpu_class": cpu_class(flags),
                "torch": metadata.version("torch"),
                "measured": time.strftime("%Y-%m-%d %H:%M:%S"),
            }
            record[key] = entry
            write_text(path, json.dumps(record, indent=2, sort_keys=True) + "\n")
    return entry


@cache
def auto_precision() -> str:
    """What `auto` means on this machine (`decided`, read once per process)."""
    return str(decided()["precision"])


def resolve_precision(choice: str, auto: Callable[[], str] | None = None) -> str:
    """`fp32` or `bf16` for `choice`; `auto` replaces the machine's decision (tests inject one)."""
    if choice not in PRECISIONS:
        raise ValueError(f"policy.precision={choice!r} is out of range: allowed {', '.join(PRECISIONS)}")
    if choice != "auto":
        return choice
    return (auto or auto_precision)()


def compute_dtype(choice: str) -> torch.dtype:
    return DTYPES[resolve_precision(choice)]
