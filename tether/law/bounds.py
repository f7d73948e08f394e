"""The step bounds of one length per reading, compiled with numba: eq. 3 over a reading's rows, and
the scalar bound of the modes 'strict', 'corner' and 'corner-all' (eq. 3 relaxed at corners by
eq. 10) in one place, `scalar`, that the law's one-pass decision and its audit both apply; the
sensing error bounds the `safe` and `rng` rules build on (χ, e_k)."""

from __future__ import annotations

import math

import numpy as np

from tether.compiled import compiled
from tether.params import Params
from tether.readings import Readings

STRICT, CORNER, CORNER_ALL = 0, 1, 2
"""Codes of the scalar bound modes (params.bound 'strict', 'corner', 'corner-all')."""

SCALAR = {"strict": STRICT, "corner": CORNER, "corner-all": CORNER_ALL}
"""The modes whose bound is one length per reading, by name."""


@compiled
def _eq3(offsets, ranges, kept, d_m, margin):
    """Eq. 3 per segment over its kept rows; d_m/2 with none."""
    out = np.empty(len(offsets) - 1)
    for s in range(len(offsets) - 1):
        farthest, any_row = 0.0, False
        for i in range(offsets[s], offsets[s + 1]):
            if kept[i] and (not any_row or ranges[i] > farthest):
                farthest, any_row = ranges[i], True
        out[s] = max(0.0, (d_m - farthest) / 2.0 - margin) if any_row else d_m / 2.0
    return out


def eq3(readings: Readings, params: Params, kept: np.ndarray | None = None) -> np.ndarray:
    """Eq. 3 per reading: max(0, (d_m − max_k r̂_k)/2 − margin) over its rows (or its `kept`
    rows); d_m/2 when there is none."""
    kept = np.ones(len(readings.ranges), dtype=np.bool_) if kept is None else kept
    return _eq3(readings.offsets, readings.ranges, kept, params.d_m, params.margin)


@compiled
def _scalar(offsets, ranges, leaders, corners, d_m, margin, mode):
    bounds = _eq3(offsets, ranges, np.ones(len(ranges), dtype=np.bool_), d_m, margin)
    for s in range(len(offsets) - 1):
        if not leaders[s] and offsets[s + 1] == offsets[s]:
            bounds[s] = 0.0
        if corners[s] and (mode == CORNER_ALL or (mode == CORNER and not leaders[s])):
            bounds[s] = math.inf
    return bounds


def scalar(readings: Readings, corners: np.ndarray, params: Params, mode: int) -> np.ndarray:
    """The scalar bound per reading of mode `mode` (STRICT, CORNER, CORNER_ALL): eq. 3 for all
    ('strict'); none (inf) for corner followers, eq. 3 for the leader ('corner', eq. 10); none for
    any corner ('corner-all', eq. 10 literally). A follower with nothing in range stays still: 0."""
    return _scalar(readings.offsets, readings.ranges, readings.leaders, corners, params.d_m, params.margin, mode)


def chord(dim: int, angle_error: float) -> float:
    """χ = sup |û − u| over measured vs true unit directions with every angle error ≤ Δθ (radians).
    2D: 2 sin(Δθ/2). 3D (independent azimuth and zenith errors, each ≤ Δθ): the exact worst case
    2 sin(Δθ/2)·√(1 + cos²(Δθ/2)) (docs/safe-bound.md, eq. S2)."""
    half = angle_error / 2.0
    if dim == 2:
        return 2.0 * math.sin(half)
    return 2.0 * math.sin(half) * math.sqrt(1.0 + math.cos(half) ** 2)


def position_error(ranges: np.ndarray, params: Params, dim: int) -> np.ndarray:
    """e_k = Δr + (r̂_k + Δr)·χ ≥ |x̂_k − x_k| (eq. S1): the error of a measured relative position."""
    return params.range_error + (ranges + params.range_error) * chord(dim, params.angle_error)
