"""Which floating-point format the policy's matmuls run in: bf16 where the CPU multiplies it natively.

`policy.precision` is `auto`, `fp32` or `bf16`. `auto` picks bf16 only on a CPU with
AMX-BF16 tiles (Intel Sapphire Rapids and later), where a bf16 matmul runs several
times faster than fp32; anywhere else bf16 is emulated or converted and brings no
speed, so `auto` keeps fp32. bf16 here means mixed precision, as `torch.autocast`
does it: matmul inputs and activations in bf16, while the master weights, the loss,
the gradients' accumulation into them and the optimiser stay fp32.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import torch

PRECISIONS = ("auto", "fp32", "bf16")
DTYPES = {"fp32": torch.float32, "bf16": torch.bfloat16}
CPUINFO = Path("/proc/cpuinfo")


def cpu_flags(cpuinfo: Path = CPUINFO) -> set[str]:
    """The CPU feature flags Linux reports (empty where there is no /proc/cpuinfo)."""
    try:
        text = cpuinfo.read_text()
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


@cache
def has_amx_bf16() -> bool:
    """True if this CPU has AMX-BF16 tiles, from the kernel's flags or, failing that, torch's probe."""
    if "amx_bf16" in cpu_flags():
        return True
    probe = getattr(torch._C._cpu, "_get_cpu_capability", None)  # private: a fallback off Linux only
    try:
        return bool(probe and probe().get("amx_bf16", False))
    except (RuntimeError, AttributeError, TypeError):
        return False


def resolve_precision(choice: str, amx: bool | None = None) -> str:
    """`fp32` or `bf16` for `choice`; `amx` overrides the detection (tests exercise both paths)."""
    if choice not in PRECISIONS:
        raise ValueError(f"policy.precision={choice!r} is out of range: allowed {', '.join(PRECISIONS)}")
    if choice != "auto":
        return choice
    return "bf16" if (has_amx_bf16() if amx is None else amx) else "fp32"


def compute_dtype(choice: str, amx: bool | None = None) -> torch.dtype:
    return DTYPES[resolve_precision(choice, amx)]
