"""The law's arithmetic on ragged rows (`tether.readings.Readings`): every computation is per
reading (a segment of rows): a sort keyed by the segment first, sums and maxima by
`np.add.reduceat` / `np.maximum.reduceat` over the segments' starts, and elementwise arithmetic.
No value of one reading enters the arithmetic of another, and a segment's arithmetic does not
depend on where it sits in the batch, so a robot's step is the same bit for bit whether it is
steered alone or among thousands, in whatever grouping and order."""

from __future__ import annotations

import math

import numpy as np

from tether.params import Params
from tether.readings import Readings

# ---------------------------------------------------------------- rows and segments


def norms(v: np.ndarray) -> np.ndarray:
    """Euclidean length of each row of v (N, dim), always as √((v₀² + v₁²) + v₂²)."""
    square = v[:, 0] * v[:, 0]
    for k in range(1, v.shape[1]):
        square = square + v[:, k] * v[:, k]
    return np.sqrt(square)


def dots(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products (a₀b₀ + a₁b₁) + a₂b₂."""
    total = a[:, 0] * b[:, 0]
    for k in range(1, a.shape[1]):
        total = total + a[:, k] * b[:, k]
    return total


def segment_sum(readings: Readings, values: np.ndarray) -> np.ndarray:
    """Per reading, the sum of its rows' values (T,): the first row plus the pairwise sum of the
    others (numpy's reduce of the segment alone); 0 for a reading with no rows."""
    total = len(readings.ranges)
    if total and readings.filled.all():
        return np.add.reduceat(values, readings.starts)
    out = np.zeros(len(readings))
    if total:
        out[readings.filled] = np.add.reduceat(values, readings.starts[readings.filled])
    return out


def segment_max(readings: Readings, values: np.ndarray, empty: float) -> np.ndarray:
    """Per reading, the maximum of its rows' values (T,); `empty` for a reading with no rows."""
    total = len(readings.ranges)
    if total and readings.filled.all():
        return np.maximum.reduceat(values, readings.starts)
    out = np.full(len(readings), empty, dtype=float)
    if total:
        out[readings.filled] = np.maximum.reduceat(values, readings.starts[readings.filled])
    return out


def flagged(readings: Readings, rows: np.ndarray) -> np.ndarray:
    """Per reading, whether any of its rows is set in the boolean rows (T,)."""
    return np.bincount(readings.owners[rows], minlength=len(readings)) > 0


def expand(readings: Readings, owners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For items owned by readings `owners` (C,): (item, row) index pairs joining each item to
    every row of its own reading, items in order and rows in reading order."""
    reps = readings.counts[owners]
    total = int(reps.sum())
    item = np.repeat(np.arange(len(owners)), reps)
    first = np.cumsum(reps) - reps
    row = np.repeat(readings.starts[owners] - first, reps) + np.arange(total)
    return item, row


def by_segment(readings: Readings, keys: np.ndarray) -> np.ndarray:
    """A permutation sorting rows by reading, then by keys (T,); rows with equal keys in any order."""
    order = np.argsort(keys)
    owners = readings.owners
    if len(readings) <= np.iinfo(np.int16).max:
        owners = owners.astype(np.int16)
    return order[np.argsort(owners[order], kind="stable")]


def unit_directions(bearings: np.ndarray) -> np.ndarray:
    """Unit vectors of bearings (T, dim − 1): 2D (cos θ, sin θ); 3D (sin θ cos φ, sin θ sin φ,
    cos θ) from columns [azimuth φ, zenith θ]."""
    units = np.empty((len(bearings), bearings.shape[1] + 1))
    if bearings.shape[1] == 1:
        theta = bearings[:, 0]
        units[:, 0] = np.cos(theta)
        units[:, 1] = np.sin(theta)
        return units
    phi, theta = bearings[:, 0], bearings[:, 1]
    sine = np.sin(theta)
    units[:, 0] = sine * np.cos(phi)
    units[:, 1] = sine * np.sin(phi)
    units[:, 2] = np.cos(theta)
    return units


def canonical(readings: Readings) -> Readings:
    """The readings with each one's rows sorted by range, then bearings: the order the law works
    in, so a step never depends on the order in which a sensor lists its neighbours. When no two
    rows of a reading share a range the order is unique, and a sort by range then a stable sort
    by reading finds it; otherwise a full lexsort decides."""
    if not len(readings.ranges):
        return readings
    ranges, bearings, owners = readings.ranges, readings.bearings, readings.owners
    order = by_segment(readings, ranges)
    ordered, mine = ranges[order], owners[order]
    if ((ordered[1:] == ordered[:-1]) & (mine[1:] == mine[:-1])).any():
        order = np.lexsort(tuple(bearings.T[::-1]) + (ranges, owners))
    return Readings(readings.dim, readings.offsets, ranges[order], bearings[order], readings.goals, readings.leaders)


# ---------------------------------------------------------------- desired steps


def limit(v: np.ndarray, length) -> np.ndarray:
    """Each row of v (N, dim) scaled down to its `length` (N,) or scalar if longer, never longer
    than it after rounding."""
    v = np.array(v, dtype=float)
    length = np.full(len(v), float(length)) if np.ndim(length) == 0 else np.asarray(length, dtype=float)
    norm = norms(v) if len(v) else np.zeros(0)
    over = norm > length
    if not over.any():
        return v
    stop = over & (length <= 0.0)
    v[stop] = 0.0
    scaled = np.flatnonzero(over & ~stop)
    if len(scaled):
        cap = length[scaled]
        out = v[scaled] * (cap / norm[scaled])[:, None]
        while True:
            long = norms(out) > cap
            if not long.any():
                break
            out[long] = out[long] * (1.0 - 2.0**-52)
        v[scaled] = out
    return v


def leader_steps(goals: np.ndarray, params: Params) -> np.ndarray:
    """The leader's desired step for each goal row (§III, rule 2): leader_speed · ĝ (zero for a zero goal)."""
    out = np.zeros_like(goals)
    length = norms(goals) if len(goals) else np.zeros(0)
    moving = length != 0.0
    if moving.any():
        out[moving] = params.leader_speed * goals[moving] / length[moving, None]
    return out


def gradient(readings: Readings, units: np.ndarray, params: Params) -> np.ndarray:
    """Eq. 14 per reading: v = 2γ Σ_k (r̂_k − d0) û_k."""
    weights = readings.ranges - params.d0
    total = np.empty((len(readings), units.shape[1]))
    for k in range(units.shape[1]):
        total[:, k] = segment_sum(readings, weights * units[:, k])
    return 2.0 * params.gain * total


# ---------------------------------------------------------------- bounds


def eq3(readings: Readings, params: Params) -> np.ndarray:
    """Eq. 3 per reading: max(0, (d_m − max_k r̂_k)/2 − margin); d_m/2 when nothing is in range."""
    if len(readings.ranges) and readings.filled.all():
        return np.maximum(0.0, (params.d_m - segment_max(readings, readings.ranges, 0.0)) / 2.0 - params.margin)
    out = np.full(len(readings), params.d_m / 2.0)
    if len(readings.ranges):
        farthest = segment_max(readings, readings.ranges, 0.0)[readings.filled]
        out[readings.filled] = np.maximum(0.0, (params.d_m - farthest) / 2.0 - params.margin)
    return out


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


def safe_radii(ranges: np.ndarray, params: Params, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Per neighbour, the radius of the ball |v| ≤ max(0, (d_m − r̂_k)/2 − margin) (eq. 3 for k alone)
    and of the disk |v − x̂_k/2| ≤ (d_max − e_k)/2 − margin (negative: no disk)."""
    ball = np.maximum(0.0, (params.d_m - ranges) / 2.0 - params.margin)
    disk = (params.d_max - position_error(ranges, params, dim)) / 2.0 - params.margin
    return ball, disk


def safe_lengths(readings: Readings, v: np.ndarray, x: np.ndarray, params: Params) -> np.ndarray:
    """Per reading, the largest s in [0, |v|] such that s·v/|v| is admissible for every neighbour
    (ball or disk, docs/safe-bound.md). Along the ray a neighbour admits s ∈ [0, b_k] ∪ [lo_k, hi_k],
    so the admissible set is a finite union of closed intervals whose maximum is |v| or an upper end
    b_k / hi_k: every candidate is tested against every neighbour of its own reading, and the
    largest admissible one is kept (0 always is)."""
    out = np.zeros(len(readings))
    if not len(readings.ranges):
        return out
    length = norms(v)
    active = (length > 0.0) & readings.filled
    if not active.any():
        return out
    owners = readings.owners
    w = np.zeros_like(v)
    w[active] = v[active] / length[active, None]
    ball, disk = safe_radii(readings.ranges, params, readings.dim)
    centre = x / 2.0
    ahead = w[owners]
    along = dots(centre, ahead)
    across = centre - along[:, None] * ahead
    reach = disk * disk - dots(across, across)
    chords = (disk >= 0.0) & (reach >= 0.0)
    root = np.sqrt(np.where(chords, reach, 0.0))
    lo = np.where(chords, along - root, math.inf)
    hi = np.where(chords, along + root, -math.inf)
    mine = active[owners]
    candidates = np.concatenate([np.flatnonzero(active), owners[mine], owners[mine]])
    values = np.concatenate([length[active], ball[mine], hi[mine]])
    keep = (values >= 0.0) & (values <= length[candidates])
    candidates, values = candidates[keep], values[keep]
    item, row = expand(readings, candidates)
    candidate = values[item]
    inside = (candidate <= ball[row]) | ((candidate >= lo[row]) & (candidate <= hi[row]))
    admitted = np.bincount(item[~inside], minlength=len(values)) == 0
    np.maximum.at(out, candidates[admitted], values[admitted])
    return out


def safe_admits(readings: Readings, x: np.ndarray, steps: np.ndarray, params: Params, tolerance: float) -> np.ndarray:
    """Per reading, whether its step lies, for every neighbour k, in the ball |v| ≤ ball_k or the
    disk |v − x̂_k/2| ≤ disk_k (`safe_radii`), each with `tolerance`; with no neighbour, a follower
    must stay still and a leader obeys d_m/2 (eq. 3)."""
    length = norms(steps) if len(steps) else np.zeros(0)
    ball, disk = safe_radii(readings.ranges, params, readings.dim)
    off = norms(steps[readings.owners] - x / 2.0) if len(x) else np.zeros(0)
    fails = ~((length[readings.owners] <= ball + tolerance) | (off <= disk + tolerance))
    ok = ~flagged(readings, fails)
    empty = ~readings.filled
    alone = np.where(readings.leaders, params.d_m / 2.0, 0.0)
    ok[empty] = length[empty] <= alone[empty] + tolerance
    return ok
