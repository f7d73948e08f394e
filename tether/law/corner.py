"""The corner test (Definition 4, eq. 9) per reading: every neighbour direction within a sector
(2D) or cone (3D) of apex angle < 180° − Δθ. In 2D the apex is 2π minus the largest circular gap
of the sorted bearings (the exact form of max θ − min θ; a row of range 0 still has its bearing's
direction, as in eq. 14); in 3D (our generalisation of eq. 9) it
is 2α with cos α = max_{|c|=1} min_k c·û_k, from a least-distance program, after a screen that
proves clear non-corners without it."""

from __future__ import annotations

import math

import numpy as np

from tether.compiled import compiled
from tether.law.rows import counted_places, norms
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
def _wrap(value, full):
    """value % full (Python's, numba's), without the fmod where value is within one turn of 0."""
    if 0.0 < value < full:
        return value
    if -full < value < 0.0:
        return value + full  # fmod(value, full) is value; the sign differs, so % adds full
    return value % full


@compiled
def _apex_2d(offsets, bearings):
    apex = np.zeros(len(offsets) - 1)
    width = 0
    for s in range(len(offsets) - 1):
        width = max(width, offsets[s + 1] - offsets[s])
    angles, values, taken = np.empty(width), np.empty(width), np.empty(width, np.bool_)
    places = np.empty(width, np.int64)
    full = 2.0 * math.pi
    for s in range(len(offsets) - 1):
        lo, hi = offsets[s], offsets[s + 1]
        if lo == hi:
            continue
        for n in range(hi - lo):
            values[n] = _wrap(bearings[lo + n, 0], full)
        if counted_places(values, hi - lo, places, taken):  # distinct, no NaN: each one's place
            for n in range(hi - lo):
                angles[places[n]] = values[n]
        else:  # a tie (or NaN): insertion
            for n in range(hi - lo):
                value = values[n]
                j = n - 1
                while j >= 0 and angles[j] > value:
                    angles[j + 1] = angles[j]
                    j -= 1
                angles[j + 1] = value
        count = hi - lo
        gap = full - (angles[count - 1] - angles[0])
        for i in range(1, count):
            gap = max(gap, angles[i] - angles[i - 1])
        apex[s] = full - gap
    return apex


def apex_2d(readings: Readings, bearings: np.ndarray) -> np.ndarray:
    """Per reading, 2π minus the largest circular gap of its rows' bearings θ mod 2π, sorted (0
    for a reading with no rows): the exact form of max θ − min θ in eq. 9."""
    return _apex_2d(readings.offsets, np.ascontiguousarray(bearings, dtype=np.float64).reshape(-1, 1))


@compiled
def _lexsorted(units):
    """The rows sorted by x, then y, then z (so the program never depends on their order)."""
    order = np.arange(units.shape[0])
    for i in range(1, len(order)):
        row, j = order[i], i - 1
        while j >= 0:
            a, b, before = units[row], units[order[j]], False
            for k in range(units.shape[1]):
                if a[k] != b[k]:
                    before = a[k] < b[k]
                    break
            if not before:
                break
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = row
    return np.ascontiguousarray(units[order])


@compiled
def _least_squares(a, columns, b):
    """min ‖a[:, columns] z − b‖ by Householder QR (a has a handful of rows: LAPACK's call costs
    more than the arithmetic)."""
    m, k = a.shape[0], len(columns)
    r = np.empty((m, k))
    for j in range(k):
        r[:, j] = a[:, columns[j]]
    y = b.copy()
    rank = min(m, k)
    for j in range(rank):
        norm = 0.0
        for i in range(j, m):
            norm += r[i, j] * r[i, j]
        norm = math.sqrt(norm)
        if norm == 0.0:
            continue
        alpha = -norm if r[j, j] > 0 else norm
        v = r[j:, j].copy()
        v[0] -= alpha
        vv = 0.0
        for i in range(len(v)):
            vv += v[i] * v[i]
        if vv == 0.0:
            continue
        for c in range(j, k):
            d = 0.0
            for i in range(len(v)):
                d += v[i] * r[j + i, c]
            f = 2.0 * d / vv
            for i in range(len(v)):
                r[j + i, c] -= f * v[i]
        d = 0.0
        for i in range(len(v)):
            d += v[i] * y[j + i]
        f = 2.0 * d / vv
        for i in range(len(v)):
            y[j + i] -= f * v[i]
    z = np.zeros(k)
    for j in range(rank - 1, -1, -1):
        total = y[j]
        for c in range(j + 1, rank):
            total -= r[j, c] * z[c]
        z[j] = total / r[j, j] if r[j, j] != 0.0 else 0.0
    return z


@compiled
def _nnls(a, b):
    """min ‖a x − b‖ over x ≥ 0 (Lawson and Hanson's active-set algorithm, as scipy.optimize.nnls)."""
    m, n = a.shape
    x, passive = np.zeros(n), np.zeros(n, dtype=np.bool_)
    scale = 0.0
    for i in range(m):
        for j in range(n):
            scale = max(scale, abs(a[i, j]))
    tol = 10.0 * max(m, n) * 2.220446049250313e-16 * max(scale, 1.0)
    for _ in range(3 * n):
        w = a.T @ (b - a @ x)
        best, t = tol, -1
        for j in range(n):
            if not passive[j] and w[j] > best:
                best, t = w[j], j
        if t < 0:
            break
        passive[t] = True
        for _ in range(3 * n):
            columns = np.flatnonzero(passive)
            z = np.zeros(n)
            if len(columns) > a.shape[0]:  # more columns than rows: LAPACK's minimum-norm solution
                z[columns] = np.linalg.lstsq(np.ascontiguousarray(a[:, columns]), b)[0]
            else:
                z[columns] = _least_squares(a, columns, b)
            if (z[columns] > tol).all():
                x = z
                break
            alpha = math.inf
            for c in columns:
                if z[c] <= tol:
                    alpha = min(alpha, x[c] / (x[c] - z[c]))
            x = x + alpha * (z - x)
            for c in columns:
                if x[c] <= tol:
                    passive[c], x[c] = False, 0.0
    return x


@compiled
def _ldp_cone(units):
    """cos α of the narrowest cone holding unit rows: max_{|c|=1} min_k c·u_k, via least-distance
    programming min ‖w‖ s.t. U w ≥ 1 (through NNLS); −1 if no open hemisphere holds them."""
    units = _lexsorted(units)
    count, dim = units.shape
    system = np.ones((dim + 1, count))
    system[:dim] = units.T
    target = np.zeros(dim + 1)
    target[dim] = 1.0
    residual = system @ _nnls(system, target) - target
    if residual[dim] > -1e-12:
        return -1.0
    w = -residual[:dim] / residual[dim]
    length = math.sqrt(np.sum(w * w))
    if not math.isfinite(length) or length == 0.0:
        return -1.0
    return np.min(units @ (w / length))


def cone_apex(rows: np.ndarray) -> float:
    """The 3D apex angle for one reading's rows (M ≥ 1): 2α with cos α = max_{|c|=1} min_k c·û_k;
    π when a row has length 0 or no open hemisphere holds them."""
    lengths = norms(rows)
    if (lengths == 0).any():
        return math.pi
    cosine = float(_ldp_cone(np.ascontiguousarray(rows / lengths[:, None])))
    if cosine <= 0.0:
        return math.pi
    return 2.0 * math.acos(min(cosine, 1.0))


@compiled
def _cones(offsets, units, which, threshold):
    """Per reading in `which`, whether its cone's apex (cone_apex) is below `threshold`."""
    out = np.zeros(len(which), dtype=np.bool_)
    for n in range(len(which)):
        lo, hi = offsets[which[n]], offsets[which[n] + 1]
        cosine = _ldp_cone(np.ascontiguousarray(units[lo:hi]))
        out[n] = cosine > 0.0 and 2.0 * math.acos(min(cosine, 1.0)) < threshold
    return out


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
    undecided = np.flatnonzero(live & (readings.counts >= 2) & ~wide)
    if len(undecided):
        corner[undecided] = _cones(readings.offsets, np.ascontiguousarray(units), undecided, threshold)
    return corner


def threshold(params: Params) -> float:
    """The apex a corner's neighbours must fit under: 180° − Δθ (eq. 9), less SLACK."""
    return math.pi - params.angle_error - SLACK


def corners(readings: Readings, rows: np.ndarray, params: Params) -> np.ndarray:
    """Definition 4 / eq. 9 per reading: every direction within a sector (2D, the rows' bearings)
    or cone (3D, the directions `rows` (T, 3)) of apex angle < 180° − Δθ; no rows is no corner."""
    if readings.dim == 2:
        return readings.filled & (apex_2d(readings, readings.bearings) < threshold(params))
    return _corners_3d(readings, rows, threshold(params))
