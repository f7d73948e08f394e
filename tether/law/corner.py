"""The corner test (Definition 4, eq. 9) per reading: every neighbour direction within a sector
(2D) or cone (3D) of apex angle < 180° − Δθ. In 2D the apex is 2π minus the largest circular gap
of the sorted bearings (the exact form of max θ − min θ); in 3D (our generalisation of eq. 9) it
is 2α with cos α = max_{|c|=1} min_k c·û_k, from a least-distance program, after a screen that
proves clear non-corners without it."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import nnls

from tether.compiled import compiled
from tether.law.kernel import norms
from tether.params import Params
from tether.readings import Readings

SLACK = 1e-12
"""Radians by which a sector must beat 180° − Δθ (eq. 9): rounding never makes a robot a corner."""

SCREEN_MARGIN = 1e-9
"""How far below cos(90° − Δθ/2) the length of a convex combination of a reading's 3D directions
must be for the screen to call it no corner without the least-distance program."""

WIDE_ITERATIONS = 24
"""Frank–Wolfe iterations of that screen (it only ever decides 'no corner', and only when sure)."""

RESOLUTION = 2.5e-6
"""Radians within which of π the 3D apex reads as π (no open hemisphere, so no corner): the
least-distance program stops at a residual of 1e-12, a hull about 1e-6 from the origin. Only a
sensor with Δθ below this sees the difference, and it errs on the safe side (eq. 3 applies)."""


@compiled
def _apex_2d(offsets, rows):
    apex = np.zeros(len(offsets) - 1)
    for s in range(len(offsets) - 1):
        lo, hi = offsets[s], offsets[s + 1]
        if lo == hi:
            continue
        angles = np.empty(hi - lo)
        pointless = False
        for i in range(lo, hi):
            pointless = pointless or (rows[i, 0] == 0.0 and rows[i, 1] == 0.0)
            angles[i - lo] = math.atan2(rows[i, 1], rows[i, 0])
        if pointless:
            apex[s] = math.pi
            continue
        angles.sort()  # equal angles in any order: the gaps are the same
        gap = 2.0 * math.pi - (angles[-1] - angles[0])
        for i in range(1, len(angles)):
            gap = max(gap, angles[i] - angles[i - 1])
        apex[s] = 2.0 * math.pi - gap
    return apex


def apex_2d(readings: Readings, rows: np.ndarray) -> np.ndarray:
    """Per reading, 2π minus the largest circular gap of the sorted angles of its rows (π if a
    row has length 0; 0 for a reading with no rows). The angle of a row (x, y) is atan2(y, x)."""
    return _apex_2d(readings.offsets, np.ascontiguousarray(rows, dtype=np.float64))


def _ldp_cone(units: np.ndarray) -> float:
    """cos α of the narrowest cone holding unit rows: max_{|c|=1} min_k c·u_k, via least-distance
    programming min ‖w‖ s.t. U w ≥ 1 (Lawson–Hanson, through NNLS); −1 if no open hemisphere holds them."""
    dim = units.shape[1]
    system = np.vstack([units.T, np.ones((1, len(units)))])
    target = np.zeros(dim + 1)
    target[-1] = 1.0
    weights, _ = nnls(system, target)
    residual = system @ weights - target
    if residual[-1] > -1e-12:
        return -1.0
    w = -residual[:dim] / residual[-1]
    length = float(np.linalg.norm(w))
    if not math.isfinite(length) or length == 0.0:
        return -1.0
    return float(np.min(units @ (w / length)))


def cone_apex(rows: np.ndarray) -> float:
    """The 3D apex angle for one reading's rows (M ≥ 1): 2α with cos α = max_{|c|=1} min_k c·û_k;
    π when a row has length 0 or no open hemisphere holds them."""
    lengths = norms(rows)
    if (lengths == 0).any():
        return math.pi
    units = rows / lengths[:, None]
    cosine = _ldp_cone(units[np.lexsort(units.T[::-1])])
    if cosine <= 0.0:
        return math.pi
    return 2.0 * math.acos(min(cosine, 1.0))


@compiled
def _screen(offsets, units, limit, iterations):
    """Per segment with 2 rows or more, whether a convex combination p of its unit rows with
    |p| < limit was found (Frank–Wolfe with exact line search on min |p|² over their hull)."""
    wide = np.zeros(len(offsets) - 1, dtype=np.bool_)
    if limit <= 0.0:
        return wide
    for s in range(len(offsets) - 1):
        lo, hi = offsets[s], offsets[s + 1]
        if hi - lo < 2:
            continue
        p = np.zeros(3)
        for i in range(lo, hi):
            for k in range(3):
                p[k] += units[i, k]
        p /= hi - lo
        for _ in range(iterations):
            square = (p[0] * p[0] + p[1] * p[1]) + p[2] * p[2]
            if square < limit * limit:
                wide[s] = True
                break
            best, vertex = math.inf, lo
            for i in range(lo, hi):
                product = (units[i, 0] * p[0] + units[i, 1] * p[1]) + units[i, 2] * p[2]
                if product < best:
                    best, vertex = product, i
            gap = square - best  # p·(p − vertex) ≥ 0; 0 at the hull's nearest point
            if not gap > 0.0:
                break
            step = p - units[vertex]
            p = p - min(1.0, gap / ((step[0] * step[0] + step[1] * step[1]) + step[2] * step[2])) * step
    return wide


def _corners_3d(readings: Readings, rows: np.ndarray, threshold: float) -> np.ndarray:
    """Eq. 9 in 3D per reading, equal to `cone_apex(rows) < threshold`.

    A single direction is a corner (its cone has apex 0). A reading whose directions have a
    convex combination p with |p| < cos(threshold/2) − SCREEN_MARGIN is not: for every unit c,
    min_k c·û_k ≤ c·p ≤ |p|, so every cone holding them has half-angle above threshold/2 (the
    rounding in p and in the program's cosine is far below the margin). Frank–Wolfe iterations
    over the reading's hull look for such a p; every other reading runs the least-distance program."""
    corner = np.zeros(len(readings), dtype=bool)
    if not len(rows):
        return corner
    lengths = norms(rows)
    zero = lengths == 0
    units = np.divide(rows, lengths[:, None], out=np.zeros_like(rows), where=~zero[:, None])
    pointless = np.zeros(len(readings), dtype=bool)
    pointless[readings.owners[zero]] = True
    live = readings.filled & ~pointless
    corner[live & (readings.counts == 1)] = True
    wide = _screen(readings.offsets, units, math.cos(threshold / 2.0) - SCREEN_MARGIN, WIDE_ITERATIONS)
    for b in np.flatnonzero(live & (readings.counts >= 2) & ~wide):
        lo = readings.starts[b]
        corner[b] = cone_apex(rows[lo : lo + readings.counts[b]]) < threshold
    return corner


def threshold(params: Params) -> float:
    """The apex a corner's neighbours must fit under: 180° − Δθ (eq. 9), less SLACK."""
    return math.pi - params.angle_error - SLACK


def corners(readings: Readings, rows: np.ndarray, params: Params) -> np.ndarray:
    """Definition 4 / eq. 9 per reading, from its rows' directions `rows` (T, dim): every
    direction within a sector (2D) / cone (3D) of apex angle < 180° − Δθ; no rows is no corner."""
    if readings.dim == 2:
        return readings.filled & (apex_2d(readings, rows) < threshold(params))
    return _corners_3d(readings, rows, threshold(params))
