"""The `safe` rule (ours, docs/safe-bound.md), compiled with numba: per neighbour a ball (eq. 3
for that neighbour alone) or a disk that holds the link whatever the sensing errors; the longest
step along a direction that every neighbour admits, and the audit of a step against it."""

from __future__ import annotations

import math

import numpy as np

from tether.compiled import compiled
from tether.law.bounds import position_error
from tether.law.rows import norm
from tether.params import Params
from tether.readings import Readings


def safe_radii(ranges: np.ndarray, params: Params, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Per neighbour, the radius of the ball |v| ≤ max(0, (d_m − r̂_k)/2 − margin) (eq. 3 for k alone)
    and of the disk |v − x̂_k/2| ≤ (d_max − e_k)/2 − margin (negative: no disk)."""
    ball = np.maximum(0.0, (params.d_m - ranges) / 2.0 - params.margin)
    disk = (params.d_max - position_error(ranges, params, dim)) / 2.0 - params.margin
    return ball, disk


@compiled
def _safe_lengths(offsets, v, x, ball, disk, kept):
    """Per segment, the largest s in [0, |v|] with s·v/|v| admissible for every kept row: along
    the ray row k admits [0, ball_k] ∪ [lo_k, hi_k] (the chord of its disk), so the answer is |v|
    or some ball_k or hi_k, whichever is largest among the candidates every kept row admits."""
    out = np.zeros(len(offsets) - 1)
    dim = v.shape[1]
    for s in range(len(offsets) - 1):
        lo, hi = offsets[s], offsets[s + 1]
        length = norm(v[s])
        if length == 0.0 or lo == hi:
            continue
        w = v[s] / length
        near = np.full(hi - lo, math.inf)
        far = np.full(hi - lo, -math.inf)
        for i in range(lo, hi):
            along = 0.0
            for k in range(dim):
                along += x[i, k] / 2.0 * w[k]
            across = 0.0
            for k in range(dim):
                d = x[i, k] / 2.0 - along * w[k]
                across += d * d
            reach = disk[i] * disk[i] - across
            if disk[i] >= 0.0 and reach >= 0.0:
                root = math.sqrt(reach)
                near[i - lo], far[i - lo] = along - root, along + root
        best = 0.0
        for c in range(-1, 2 * (hi - lo)):  # candidates: |v|, then each row's ball_k and hi_k
            if c < 0:
                value = length
            elif not kept[lo + c // 2]:
                continue
            else:
                value = ball[lo + c // 2] if c % 2 == 0 else far[c // 2]
            if not (0.0 <= value <= length) or value <= best:
                continue
            admitted = True
            for i in range(lo, hi):
                if kept[i] and not (value <= ball[i] or near[i - lo] <= value <= far[i - lo]):
                    admitted = False
                    break
            if admitted:
                best = value
        out[s] = best
    return out


def safe_lengths(
    readings: Readings, v: np.ndarray, x: np.ndarray, params: Params, kept: np.ndarray | None = None
) -> np.ndarray:
    """Per reading, the largest s in [0, |v|] such that s·v/|v| is admissible for every neighbour
    (or every `kept` one): the ball or the disk (docs/safe-bound.md). Along the ray a neighbour
    admits s ∈ [0, b_k] ∪ [lo_k, hi_k], so the largest admissible length is |v| or an upper end
    b_k / hi_k: every candidate is tested against every neighbour of its own reading (0 always is)."""
    ball, disk = safe_radii(readings.ranges, params, readings.dim)
    kept = np.ones(len(readings.ranges), dtype=np.bool_) if kept is None else kept
    return _safe_lengths(readings.offsets, np.ascontiguousarray(v, dtype=np.float64), x, ball, disk, kept)


@compiled
def _safe_admits(offsets, leaders, x, steps, ball, disk, kept, alone_leader, tolerance):
    out = np.ones(len(offsets) - 1, dtype=np.bool_)
    for s in range(len(offsets) - 1):
        length = norm(steps[s])
        lo, hi = offsets[s], offsets[s + 1]
        if lo == hi:
            out[s] = length <= (alone_leader if leaders[s] else 0.0) + tolerance
            continue
        for i in range(lo, hi):
            if not kept[i] or length <= ball[i] + tolerance:
                continue
            off = 0.0
            for k in range(steps.shape[1]):
                d = steps[s, k] - x[i, k] / 2.0
                off += d * d
            if not math.sqrt(off) <= disk[i] + tolerance:
                out[s] = False
                break
    return out


def safe_admits(
    readings: Readings,
    x: np.ndarray,
    steps: np.ndarray,
    params: Params,
    tolerance: float,
    kept: np.ndarray | None = None,
) -> np.ndarray:
    """Per reading, whether its step lies, for every neighbour k (or every `kept` one), in the ball
    |v| ≤ ball_k or the disk |v − x̂_k/2| ≤ disk_k (`safe_radii`), each with `tolerance`; with no
    neighbour, a follower must stay still and a leader obeys d_m/2 (eq. 3)."""
    ball, disk = safe_radii(readings.ranges, params, readings.dim)
    kept = np.ones(len(readings.ranges), dtype=np.bool_) if kept is None else kept
    return _safe_admits(
        readings.offsets,
        readings.leaders,
        x,
        np.ascontiguousarray(steps, dtype=np.float64),
        ball,
        disk,
        kept,
        params.d_m / 2.0,
        tolerance,
    )
