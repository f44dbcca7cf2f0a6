"""Smoothness: spectral arc length (SPARC) of the end-effector speed profile.

Balasubramanian, Melendez-Calderon, Roby-Brami, Burdet (2015), "On the analysis
of movement smoothness", J NeuroEng Rehab 12:112. For a speed profile v of N
samples at rate f_s:

    nfft  = 2^(ceil(log2 N) + padlevel)               zero padding refines the spectrum
    M(f)  = |FFT_nfft(v)(f)| / max_f |FFT_nfft(v)(f)|  normalised magnitude, f = k f_s / nfft
    f_c'  = max{ f <= fc : M(f) >= amp_th }           adaptive cut-off (drops the noise floor)
    SPARC = -sum_k sqrt((df / f_c')^2 + (dM_k)^2)      over consecutive bins in [0, f_c']

Frequencies are taken from 0 (the paper's interval [0, w_c]); for a speed
profile the DC bin is the spectrum's maximum anyway. Frequencies above
Nyquist are never used, so fc is effectively min(fc, f_s / 2). SPARC is
negative; closer to 0 = smoother, so it is the score as is.

Which speed profile is open in the paper ("the movement speed profile"); `signal` picks it:
- `ee_speed` (default): the end-effector speed |d p / dt|, p = states[:, ee_columns];
- `action_norm`: the norm of each step's action ||a_t[action_columns]|| (None = every
  column, gripper included, as the seed paper's public code does).

Undefined cases raise instead of inventing a value: a demo with T < 2 has no
finite-difference speed, and an end effector that never moves has an all-zero
spectrum that cannot be normalised.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from study.data.demos import DemoView
from study.metrics import features
from study.metrics.base import require, require_columns, require_int
from study.metrics.registry import register_metric

SIGNALS = ("ee_speed", "action_norm")


def sparc(
    speed: np.ndarray, rate_hz: float, padlevel: int = 4, fc: float = 10.0, amp_th: float = 0.05
) -> float:
    """SPARC of one speed profile (1-D, N >= 1 samples at `rate_hz`)."""
    speed = np.asarray(speed, dtype=np.float64)
    if speed.ndim != 1 or len(speed) == 0:
        raise ValueError(f"sparc needs a non-empty 1-D speed profile, got shape {speed.shape}")
    nfft = _nfft(len(speed), padlevel)
    block = np.zeros((1, nfft))
    block[0, : len(speed)] = speed
    return float(_sparc_rows(block, rate_hz, fc, amp_th)[0])


def _nfft(n: int | np.ndarray, padlevel: int) -> np.ndarray:
    return 2 ** (np.ceil(np.log2(n)).astype(np.intp) + padlevel)


def _sparc_rows(block: np.ndarray, rate_hz: float, fc: float, amp_th: float) -> np.ndarray:
    """SPARC of each row of `block` (g, nfft): speed profiles already zero-padded to nfft."""
    nfft = block.shape[1]
    magnitude = np.abs(np.fft.rfft(block, axis=1))
    peak = magnitude.max(axis=1)
    if (peak == 0).any():
        raise ValueError("sparc is undefined for an all-zero speed profile (the end effector never moves)")
    freqs = np.arange(magnitude.shape[1]) * (rate_hz / nfft)
    m = magnitude[:, freqs <= fc] / peak[:, None]
    # Adaptive cut-off: the last bin whose normalised magnitude reaches amp_th.
    last = m.shape[1] - 1 - np.argmax((m >= amp_th)[:, ::-1], axis=1)
    f_cut = np.where(last > 0, last * (rate_hz / nfft), 1.0)  # last == 0: a single bin, arc length 0
    df = (rate_hz / nfft) / f_cut
    segments = np.sqrt(df[:, None] ** 2 + np.diff(m, axis=1) ** 2)
    inside = np.arange(m.shape[1] - 1)[None, :] < last[:, None]
    return -(segments * inside).sum(axis=1)


@register_metric(order=1, paper=True)
@dataclass
class Smoothness:
    """SPARC of a speed profile (`signal`: end-effector speed or action norm); higher = smoother."""

    name: str = "smoothness"
    label: ClassVar[str] = "smoothness"
    family: ClassVar[str] = "action-only"
    rate_hz: float = 20.0
    padlevel: int = 4
    fc: float = 10.0
    amp_th: float = 0.05
    ee_columns: Sequence[int] = (0, 1, 2)
    signal: str = "ee_speed"
    action_columns: Sequence[int] | None = None

    def __post_init__(self) -> None:
        require(self.signal in SIGNALS, "signal", self.signal, " | ".join(SIGNALS))
        self.action_columns = require_columns("action_columns", self.action_columns)
        self.ee_columns = tuple(int(c) for c in self.ee_columns)
        require(self.rate_hz > 0, "rate_hz", self.rate_hz, "> 0")
        self.padlevel = require_int("padlevel", self.padlevel, 0, 10)
        require(self.fc > 0, "fc", self.fc, "> 0")
        require(0 < self.amp_th < 1, "amp_th", self.amp_th, "(0, 1)")
        require(
            len(self.ee_columns) >= 1 and min(self.ee_columns) >= 0,
            "ee_columns",
            self.ee_columns,
            "a non-empty list of state column indices >= 0",
        )

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        d_s = views[0].states.shape[1]
        if max(self.ee_columns) >= d_s:
            raise ValueError(
                f"metric.ee_columns={list(self.ee_columns)} is out of range for states with {d_s} columns"
            )
        short = [i for i, v in enumerate(views) if v.length < 2 and self.signal == "ee_speed"]
        if short:
            raise ValueError(
                f"smoothness needs demos of T >= 2 steps; the demo at position {short[0]} "
                f"has T={views[short[0]].length}"
            )
        return features.per_chunk(views, self._score_chunk)

    def _speed(self, views: Sequence[DemoView]) -> features.Ragged:
        """(sum T, 1) the speed profile of each demo: |dp/dt| from states, or ||a_t|| from actions."""
        if self.signal == "action_norm":
            acts = features.columns(features.actions(views), self.action_columns, "metric.action_columns")
            return features.Ragged(np.linalg.norm(acts.data, axis=1, keepdims=True), acts.lengths)
        s = features.states(views)
        velocity = features.differences(features.Ragged(s.data[:, self.ee_columns], s.lengths))
        return features.Ragged(
            np.linalg.norm(velocity.data, axis=1, keepdims=True) * self.rate_hz, velocity.lengths
        )

    def _score_chunk(self, views: Sequence[DemoView]) -> np.ndarray:
        speed = self._speed(views)
        nfft = _nfft(speed.lengths, self.padlevel)
        scores = np.empty(speed.n)
        for width in np.unique(nfft):  # demos of similar length share an FFT size
            rows = np.flatnonzero(nfft == width)
            scores[rows] = _sparc_rows(
                features.padded(speed, rows, int(width)), self.rate_hz, self.fc, self.amp_th
            )
        return scores
