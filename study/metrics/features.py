"""Trajectory-level features shared by several metrics, vectorised over ragged pools.

Demos in a pool have different lengths (truncation, real logs), so per-demo
loops would dominate the cost at 10^5 demos. Every feature here works on a
`Ragged` array: the demos' rows concatenated, plus their lengths, so one
numpy call (`reduceat`, fancy indexing) covers many demos. Pool-level
features go through `per_chunk`, CHUNK demos at a time: per-demo features
do not depend on the chunking, and temporaries of a few MB are recycled by
the allocator where pool-sized ones (GBs at 10^5 demos) would be page-faulted
in afresh by every numpy call, which costs more than the arithmetic.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from study.data.demos import DemoView

CHUNK = 2048  # demos per chunk: ~16 MB of (100, 10) float64 states


def per_chunk(views: Sequence[DemoView], feature: Callable[[Sequence[DemoView]], np.ndarray]) -> np.ndarray:
    """`feature` of the whole pool, computed CHUNK views at a time and concatenated along axis 0."""
    _same_width({v.states.shape[1] for v in views}, "state")
    _same_width({v.actions.shape[1] for v in views}, "action")
    return np.concatenate([feature(views[i : i + CHUNK]) for i in range(0, len(views), CHUNK)])


def _same_width(widths: set[int], what: str) -> None:
    if len(widths) > 1:
        raise ValueError(f"all demos must have the same number of {what} columns, got {sorted(widths)}")


@dataclass(frozen=True)
class Ragged:
    """Rows of n segments concatenated: `data` (sum(lengths), d), `lengths` (n,), lengths >= 0."""

    data: np.ndarray
    lengths: np.ndarray

    @property
    def starts(self) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(self.lengths)[:-1]]).astype(np.intp)

    @property
    def n(self) -> int:
        return len(self.lengths)

    @classmethod
    def stack(cls, arrays: Sequence[np.ndarray], what: str) -> Ragged:
        """Concatenate 2-D arrays sharing their column count; `what` names them in errors."""
        _same_width({a.shape[1] for a in arrays}, what)
        lengths = np.array([len(a) for a in arrays], dtype=np.intp)
        return cls(np.concatenate(arrays, axis=0), lengths)


def states(views: Sequence[DemoView]) -> Ragged:
    return Ragged.stack([v.states for v in views], "state")


def actions(views: Sequence[DemoView]) -> Ragged:
    return Ragged.stack([v.actions for v in views], "action")


def differences(r: Ragged) -> Ragged:
    """First differences x[t+1] - x[t] inside each segment (a segment of T rows gives T-1)."""
    diff = np.diff(r.data, axis=0)
    # Row starts[i] - 1 of `diff` straddles segments i-1 and i; drop those boundary rows.
    ends = np.cumsum(r.lengths)[:-1] - 1
    keep = np.ones(len(diff), dtype=bool)
    keep[ends[(ends >= 0) & (ends < len(diff))]] = False
    return Ragged(diff[keep], np.maximum(r.lengths - 1, 0))


def _per_segment(r: Ragged, reduce: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """(n, d) `reduce(data, starts, lengths)` over the non-empty segments, 0 for empty ones."""
    out = np.zeros((r.n, r.data.shape[1]))
    full = r.lengths > 0
    if full.any():
        lengths = r.lengths[full]
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])  # empty segments hold no rows
        out[full] = reduce(r.data, starts, lengths)
    return out


def _mean(data: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    return np.add.reduceat(data, starts, axis=0) / lengths[:, None]


def _std(data: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    # Two-pass (subtract the segment mean first): no cancellation in E[x^2] - E[x]^2.
    centred = data - np.repeat(_mean(data, starts, lengths), lengths, axis=0)
    np.square(centred, out=centred)
    return np.sqrt(np.add.reduceat(centred, starts, axis=0) / lengths[:, None])


def mean(r: Ragged) -> np.ndarray:
    """(n, d) per-segment, per-column mean; 0 for empty segments."""
    return _per_segment(r, _mean)


def total(r: Ragged) -> np.ndarray:
    """(n, d) per-segment, per-column sum; 0 for empty segments."""
    return _per_segment(r, lambda data, starts, _: np.add.reduceat(data, starts, axis=0))


def std(r: Ragged) -> np.ndarray:
    """(n, d) per-segment, per-column standard deviation (ddof 0); 0 for empty segments."""
    return _per_segment(r, _std)


def summary(r: Ragged) -> np.ndarray:
    """(n, 4 d) per-column mean, std, min and max of each segment; 0 for empty segments."""
    lowest = _per_segment(r, lambda data, starts, _: np.minimum.reduceat(data, starts, axis=0))
    highest = _per_segment(r, lambda data, starts, _: np.maximum.reduceat(data, starts, axis=0))
    return np.concatenate([mean(r), std(r), lowest, highest], axis=1)


def action_summary(views: Sequence[DemoView]) -> np.ndarray:
    """(n, 8 d_a): summary of the actions and of their step-to-step changes.

    The actions capture where the operator drove the arm; their differences
    capture how abruptly (noise, tremor and jerky corrections live there).
    """

    def chunk(part: Sequence[DemoView]) -> np.ndarray:
        acts = actions(part)
        return np.concatenate([summary(acts), summary(differences(acts))], axis=1)

    return per_chunk(views, chunk)


def abs_action_summary(views: Sequence[DemoView]) -> np.ndarray:
    """(n, 5 d_a): mean, std, max, min and root mean square of each action column's magnitude |a|.

    The seed paper's public code summarises actions this way (magnitudes, no differences); the
    `author_code` reading uses it for the isolation forest and kNN.
    """

    def chunk(part: Sequence[DemoView]) -> np.ndarray:
        acts = actions(part)
        mags = Ragged(np.abs(acts.data), acts.lengths)
        average, spread, lowest, highest = np.split(summary(mags), 4, axis=1)
        rms = np.sqrt(mean(Ragged(np.square(acts.data), acts.lengths)))
        return np.concatenate([average, spread, highest, lowest, rms], axis=1)

    return per_chunk(views, chunk)


def state_summary(views: Sequence[DemoView]) -> np.ndarray:
    """(n, 2 d_s): each state column's mean and std over the demo (where it went, how widely)."""
    return per_chunk(views, lambda part: np.concatenate([mean(states(part)), std(states(part))], axis=1))


def columns(r: Ragged, cols: Sequence[int] | None, what: str) -> Ragged:
    """`r` restricted to the columns `cols` (None = all); an index past the width is an error."""
    if cols is None:
        return r
    if max(cols) >= r.data.shape[1]:
        raise ValueError(f"{what}={list(cols)} is out of range for data with {r.data.shape[1]} columns")
    return Ragged(r.data[:, list(cols)], r.lengths)


def state_paths(views: Sequence[DemoView], n_points: int) -> np.ndarray:
    """(n, n_points, d_s) each demo's state trajectory resampled over normalised time."""
    return per_chunk(views, lambda part: resample(states(part), n_points))


def resample(r: Ragged, n_points: int) -> np.ndarray:
    """(n, n_points, d): each segment linearly interpolated at n_points evenly spaced normalised times.

    Normalised time u in [0, 1] maps to fractional row u (T - 1), so demos of
    any length T >= 1 become comparable; a one-row segment is held constant.
    """
    if (r.lengths < 1).any():
        raise ValueError("resampling needs every segment to have at least one row")
    u = np.linspace(0.0, 1.0, n_points)
    pos = u[None, :] * (r.lengths[:, None] - 1)  # (n, n_points) fractional row inside the segment
    lo = np.floor(pos).astype(np.intp)
    hi = np.minimum(lo + 1, r.lengths[:, None] - 1)
    w = (pos - lo)[..., None]
    base = r.starts[:, None]
    # a + w (b - a), in place: at 10^5 demos each temporary is hundreds of MB.
    out, upper = r.data[base + lo], r.data[base + hi]
    upper -= out
    upper *= w
    out += upper
    return out


def padded(r: Ragged, rows: np.ndarray, width: int) -> np.ndarray:
    """(len(rows), width) the 1-column segments `rows` of r, left-aligned and zero-padded."""
    lengths, starts = r.lengths[rows], r.starts[rows]
    out = np.zeros((len(rows), width))
    row = np.repeat(np.arange(len(rows)), lengths)
    col = np.arange(lengths.sum()) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    out[row, col] = r.data[np.repeat(starts, lengths) + col, 0]
    return out


def canonical_order(x: np.ndarray) -> np.ndarray:
    """Row indices that sort the rows of `x` by content, so whatever draws a random subset of rows
    (an isolation forest's subsamples, a reference set) draws the same demos in any input order."""
    return np.lexsort(x.T[::-1])
