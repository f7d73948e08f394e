"""The Local Steering Strategy of agents.steering, vectorised over every reading of a batch.

The rows (neighbours) of all readings of one dimension are laid end to end; reading b owns the
segment starts[b] : starts[b] + counts[b]. Every computation is per segment: a sort keyed by the
segment first, sums and maxima by `np.add.reduceat` / `np.maximum.reduceat` over the segments'
starts, and elementwise arithmetic. No value of one reading enters the arithmetic of another, and
a segment's arithmetic does not depend on where it sits in the batch, so a robot's command is the
same bit for bit whether it is steered alone (`agents.steering.steer` is this code on a batch of
one) or among thousands, in whatever grouping and order.

Per-robot code of agents.steering is kept where vectorising is unreasonable: costs 'exact' and
'farthest' (their desired steps), and the 3D corner test of a reading that a vectorised screen
cannot prove no corner (the least-distance program of `apex_angle`); each runs on its segment alone.

Malformed readings raise nothing here: each becomes a WireError (with its Rejection reason) in its
own place of the result, and the others are steered as if it had not been in the batch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agents.steering import (
    CORNER_SLACK,
    Decision,
    _ldp_cone,
    exact_target,
    farthest_target,
    safe_radii,
)
from tether.errors import WireError
from tether.params import Params
from tether.wire.codec import Rejection
from tether.wire.messages import Reading

SCREEN_MARGIN = 1e-9
"""How far below cos(90° − Δθ/2) the length of a convex combination of a reading's 3D directions
must be for the screen to call it no corner without the least-distance program (`_corners_3d`)."""

WIDE_ITERATIONS = 24
"""Frank–Wolfe iterations of that screen (it only ever decides 'no corner', and only when sure)."""

SCREEN_BATCH = 32
"""Fewest undecided 3D readings for which the screen runs at all; it never changes an answer."""


# ---------------------------------------------------------------- layout of a batch


class Layout:
    """Where each reading's rows lie in the concatenated arrays: counts (B,), starts (B,), the
    segment of every row (T,), and which readings have any row."""

    __slots__ = ("counts", "starts", "seg", "filled", "rows", "full")

    def __init__(self, counts: np.ndarray):
        self.counts = np.asarray(counts, dtype=np.int64).reshape(-1)
        ends = np.cumsum(self.counts)
        self.starts = ends - self.counts
        self.rows = int(ends[-1]) if len(ends) else 0
        self.seg = np.repeat(np.arange(len(self.counts)), self.counts)
        self.filled = self.counts > 0
        self.full = bool(self.filled.all())  # no empty segment

    def __len__(self) -> int:
        return len(self.counts)

    def sum(self, values: np.ndarray) -> np.ndarray:
        """Per-segment sum of values (T,): the first row plus the pairwise sum of the others
        (numpy's reduce of the segment alone); 0 for an empty segment."""
        if self.full and self.rows:
            return np.add.reduceat(values, self.starts)
        out = np.zeros(len(self.counts))
        if self.rows:
            out[self.filled] = np.add.reduceat(values, self.starts[self.filled])
        return out

    def max(self, values: np.ndarray, empty: float) -> np.ndarray:
        """Per-segment maximum of values (T,); `empty` for an empty segment."""
        if self.full and self.rows:
            return np.maximum.reduceat(values, self.starts)
        out = np.full(len(self.counts), empty, dtype=float)
        if self.rows:
            out[self.filled] = np.maximum.reduceat(values, self.starts[self.filled])
        return out

    def flagged(self, rows: np.ndarray) -> np.ndarray:
        """Per segment, whether any of its rows is set in the boolean rows (T,)."""
        return np.bincount(self.seg[rows], minlength=len(self.counts)) > 0


def norms(v: np.ndarray) -> np.ndarray:
    """Euclidean length of each row of v (N, dim), always as √((v₀² + v₁²) + v₂²)."""
    square = v[:, 0] * v[:, 0]
    for k in range(1, v.shape[1]):
        square = square + v[:, k] * v[:, k]
    return np.sqrt(square)


def _dots(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products (a₀b₀ + a₁b₁) + a₂b₂."""
    total = a[:, 0] * b[:, 0]
    for k in range(1, a.shape[1]):
        total = total + a[:, k] * b[:, k]
    return total


def _expand(layout: Layout, owners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For items owned by segments `owners` (C,): (item, row) index pairs joining each item to
    every row of its own segment, items in order and rows in segment order."""
    reps = layout.counts[owners]
    total = int(reps.sum())
    item = np.repeat(np.arange(len(owners)), reps)
    first = np.cumsum(reps) - reps
    row = np.repeat(layout.starts[owners] - first, reps) + np.arange(total)
    return item, row


@dataclass(frozen=True, eq=False)
class Segments:
    """Validated readings of one dimension, neighbours in the canonical order of each reading
    (by range, then bearings): ranges (T,), unit directions (T, dim), positions x̂ (T, dim);
    goals (B, dim) and the leader flags (B,)."""

    dim: int
    layout: Layout
    ranges: np.ndarray
    units: np.ndarray
    x: np.ndarray
    goals: np.ndarray
    leaders: np.ndarray


def unit_directions(bearings: np.ndarray) -> np.ndarray:
    """Unit vectors of bearings (T, dim − 1), as `agents.steering.directions`: 2D (cos θ, sin θ);
    3D (sin θ cos φ, sin θ sin φ, cos θ) from columns [azimuth φ, zenith θ]."""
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


def _by_segment(layout: Layout, keys: np.ndarray) -> np.ndarray:
    """A permutation sorting rows by segment, then by keys (T,); rows with equal keys in any order."""
    order = np.argsort(keys)
    seg = layout.seg.astype(np.int16) if len(layout) <= np.iinfo(np.int16).max else layout.seg
    return order[np.argsort(seg[order], kind="stable")]


def canonical_order(layout: Layout, ranges: np.ndarray, bearings: np.ndarray) -> np.ndarray:
    """The permutation sorting rows by segment, then range, then bearings (each reading's canonical
    order, as agents.steering's `_neighbours`): np.lexsort of those keys. When no two rows of a
    segment share a range the order is unique, and a sort by range then a stable sort by segment
    finds it faster; otherwise the full lexsort decides."""
    order = _by_segment(layout, ranges)
    sorted_ranges, sorted_seg = ranges[order], layout.seg[order]
    if ((sorted_ranges[1:] == sorted_ranges[:-1]) & (sorted_seg[1:] == sorted_seg[:-1])).any():
        order = np.lexsort(tuple(bearings.T[::-1]) + (ranges, layout.seg))
    return order


def _segments(dim: int, layout: Layout, ranges: np.ndarray, bearings: np.ndarray, goals: np.ndarray,
              leaders: np.ndarray) -> Segments:
    if layout.rows:
        order = canonical_order(layout, ranges, bearings)
        ranges, bearings = ranges[order], bearings[order]
    else:
        ranges, bearings = np.zeros(0), np.zeros((0, dim - 1))
    units = unit_directions(bearings)
    return Segments(dim, layout, ranges, units, ranges[:, None] * units, goals, leaders)


# ---------------------------------------------------------------- validation

_FLOAT = np.dtype(float)


def _checked_shapes(reading: Reading) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, WireError | None]:
    """The per-reading checks that need no arithmetic, in the order steer applies them. Raises the
    shape errors; returns a goal error to apply only if the neighbours turn out well formed."""
    dim = reading.dim
    if dim not in (2, 3):
        raise WireError(Rejection.SCHEMA, f"reading dim must be 2 or 3, got {dim}")
    ranges, bearings = reading.ranges, reading.bearings
    if ranges.__class__ is not np.ndarray or ranges.dtype != _FLOAT:
        ranges = np.asarray(ranges, dtype=float)
    if ranges.ndim != 1:
        raise WireError(Rejection.SCHEMA, f"ranges must be (M,), got shape {ranges.shape}")
    if bearings.__class__ is not np.ndarray or bearings.dtype != _FLOAT:
        bearings = np.asarray(bearings, dtype=float)
    shape = (ranges.size, dim - 1)
    if bearings.shape != shape:
        if bearings.size != ranges.size * (dim - 1):
            raise WireError(Rejection.SCHEMA, f"bearings shape {bearings.shape} does not match {ranges.size} ranges in {dim}D")
        bearings = bearings.reshape(shape)
    if reading.goal is None:
        return ranges, bearings, None, None
    goal = np.asarray(reading.goal, dtype=float)
    if goal.shape != (dim,):
        return ranges, bearings, None, WireError(Rejection.SCHEMA, f"goal must have shape ({dim},), got {goal.shape}")
    if not np.isfinite(goal).all():
        return ranges, bearings, None, WireError(Rejection.NON_FINITE, "goal holds NaN or inf")
    return ranges, bearings, goal, None


def _row_errors(layout: Layout, ranges: np.ndarray, bearings: np.ndarray) -> list[WireError | None]:
    """Per segment, the error of its neighbour rows (NaN/inf first, then a negative range)."""
    if not layout.rows:
        return [None] * len(layout)
    with np.errstate(over="ignore", invalid="ignore"):
        total = float(ranges.sum()) + float(bearings.sum())
    if math.isfinite(total) and float(ranges.min()) >= 0.0:
        return [None] * len(layout)  # (an overflowing sum of finite values just takes the long way)
    finite = np.isfinite(ranges) & np.isfinite(bearings).all(axis=1)
    nonfinite = layout.flagged(~finite)
    negative = layout.flagged(ranges < 0)
    if not (nonfinite.any() or negative.any()):
        return [None] * len(layout)
    errors: list[WireError | None] = []
    for bad, below in zip(nonfinite.tolist(), negative.tolist()):
        if bad:
            errors.append(WireError(Rejection.NON_FINITE, "reading holds NaN or inf"))
        elif below:
            errors.append(WireError(Rejection.SCHEMA, "negative range"))
        else:
            errors.append(None)
    return errors


def _valid(dim: int, counts: np.ndarray, ranges: np.ndarray, bearings: np.ndarray, goals: np.ndarray,
           leaders: np.ndarray, goal_errors: list[WireError | None]) -> tuple[Segments, np.ndarray, list]:
    """Segments of the well-formed readings, their indices among the given ones, and every
    reading's error (None if well formed)."""
    layout = Layout(counts)
    errors = _row_errors(layout, ranges, bearings)
    errors = [row if row is not None else goal for row, goal in zip(errors, goal_errors)]
    keep = np.array([e is None for e in errors], dtype=bool)
    if not keep.all():
        rows = keep[layout.seg]
        layout = Layout(layout.counts[keep])
        ranges, bearings, goals, leaders = ranges[rows], bearings[rows], goals[keep], leaders[keep]
    return _segments(dim, layout, ranges, bearings, goals, leaders), np.flatnonzero(keep), errors


# ---------------------------------------------------------------- the pieces of the law


def limit_rows(v: np.ndarray, length) -> np.ndarray:
    """Each row of v (N, dim) scaled down to its `length` (N,) or scalar if longer, never longer
    than it after rounding (the row-wise form of `agents.steering.limit`)."""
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


def leader_rows(goals: np.ndarray, params: Params) -> np.ndarray:
    """The leader's desired step for each goal row (§III, rule 2): leader_speed · ĝ (zero for a zero goal)."""
    goals = np.asarray(goals, dtype=float)
    out = np.zeros_like(goals)
    length = norms(goals) if len(goals) else np.zeros(0)
    moving = length != 0.0
    if moving.any():
        out[moving] = params.leader_speed * goals[moving] / length[moving, None]
    return out


def gradient_rows(layout: Layout, ranges: np.ndarray, units: np.ndarray, params: Params) -> np.ndarray:
    """Eq. 14 per segment: v = 2γ Σ_k (r̂_k − d0) û_k."""
    weights = ranges - params.d0
    total = np.empty((len(layout), units.shape[1]))
    for k in range(units.shape[1]):
        total[:, k] = layout.sum(weights * units[:, k])
    return 2.0 * params.gain * total


def apex_2d(layout: Layout, rows: np.ndarray) -> np.ndarray:
    """Per segment, 2π minus the largest circular gap of the sorted angles of its rows (π if a
    row has length 0; 0 for an empty segment): the 2D apex angle of `agents.steering.apex_angle`.
    The angle of a row (x, y) is atan2(y, x), which needs no normalising."""
    apex = np.zeros(len(layout))
    if not layout.rows:
        return apex
    pointless = layout.flagged((rows[:, 0] == 0.0) & (rows[:, 1] == 0.0))
    angles = np.arctan2(rows[:, 1], rows[:, 0])
    angles = angles[_by_segment(layout, angles)]  # equal angles in any order: the gaps are the same
    gaps = np.empty(layout.rows)
    gaps[:-1] = angles[1:] - angles[:-1]
    first = layout.starts[layout.filled]
    last = first + layout.counts[layout.filled] - 1
    gaps[last] = 2.0 * math.pi - (angles[last] - angles[first])
    apex[layout.filled] = 2.0 * math.pi - np.maximum.reduceat(gaps, first)
    apex[pointless] = math.pi
    return apex


def cone_apex(rows: np.ndarray) -> float:
    """The 3D apex angle of `agents.steering.apex_angle` for one reading's rows (M ≥ 1, dim 3):
    2α with cos α = max_{|c|=1} min_k c·û_k by the least-distance program; π when a row has
    length 0 or no open hemisphere holds them."""
    lengths = norms(rows)
    if (lengths == 0).any():
        return math.pi
    units = rows / lengths[:, None]
    cosine = _ldp_cone(units[np.lexsort(units.T[::-1])])
    if cosine <= 0.0:
        return math.pi
    return 2.0 * math.acos(min(cosine, 1.0))


def _wide(units: np.ndarray, limit: float, iterations: int) -> np.ndarray:
    """For each set of unit rows units[s] (S, M, 3), whether a convex combination p of them with
    |p| < limit was found (Frank–Wolfe with exact line search on min |p|² over their hull)."""
    wide = np.zeros(len(units), dtype=bool)
    if limit <= 0.0:
        return wide
    live = np.arange(len(units))
    p = units.mean(axis=1)
    for _ in range(iterations):
        square = _dots(p, p)
        found = square < limit * limit
        wide[live[found]] = True
        dots = (units[:, :, 0] * p[:, None, 0] + units[:, :, 1] * p[:, None, 1]) + units[:, :, 2] * p[:, None, 2]
        k = np.argmin(dots, axis=1)
        pick = np.arange(len(live))
        vertex = units[pick, k]
        gap = square - dots[pick, k]  # p·(p − vertex) ≥ 0; 0 at the hull's nearest point
        going = ~found & (gap > 0.0)
        if not going.any():
            break
        live, units, p, vertex, gap = live[going], units[going], p[going], vertex[going], gap[going]
        step = p - vertex
        p = p - np.minimum(1.0, gap / _dots(step, step))[:, None] * step
    return wide


def _corners_3d(layout: Layout, rows: np.ndarray, threshold: float) -> np.ndarray:
    """Eq. 9 in 3D per segment, equal to `cone_apex(rows) < threshold` (agents.steering.apex_angle).

    A single direction is a corner (the program's cone around it has apex 0). A segment whose
    directions have a convex combination p with |p| < cos(threshold/2) − SCREEN_MARGIN is not: for
    every unit c, min_k c·û_k ≤ c·p ≤ |p|, so every cone holding them, the program's included, has
    half-angle above threshold/2 (the rounding in p and in the program's cosine is far below the
    margin), and the program answers π or an apex above threshold. Frank–Wolfe iterations over the
    segment's hull look for such a p (in batches of SCREEN_BATCH readings or more); every other
    segment runs the least-distance program."""
    corner = np.zeros(len(layout), dtype=bool)
    if not layout.rows:
        return corner
    lengths = norms(rows)
    zero = lengths == 0
    units = np.divide(rows, lengths[:, None], out=np.zeros_like(rows), where=~zero[:, None])
    live = layout.filled & ~layout.flagged(zero)
    corner[live & (layout.counts == 1)] = True
    several = np.flatnonzero(live & (layout.counts >= 2))
    if not len(several):
        return corner
    wide = np.zeros(len(several), dtype=bool)
    if len(several) >= SCREEN_BATCH:  # below that, the iterations cost more than the programs they save
        counts = layout.counts[several]
        columns = np.minimum(np.arange(int(counts.max()))[None, :], counts[:, None] - 1)  # pad with the last row
        sets = units[layout.starts[several][:, None] + columns]
        wide = _wide(sets, math.cos(threshold / 2.0) - SCREEN_MARGIN, WIDE_ITERATIONS)
    for b in several[~wide]:
        lo = layout.starts[b]
        corner[b] = cone_apex(rows[lo:lo + layout.counts[b]]) < threshold
    return corner


def corners_of(layout: Layout, rows: np.ndarray, params: Params) -> np.ndarray:
    """Definition 4 / eq. 9 per segment: every direction within a sector (2D) / cone (3D) of apex
    angle < 180° − Δθ (by CORNER_SLACK); an empty segment is no corner."""
    threshold = math.pi - params.angle_error - CORNER_SLACK
    if rows.shape[1] == 2:
        return layout.filled & (apex_2d(layout, rows) < threshold)
    return _corners_3d(layout, rows, threshold)


def eq3_bounds(layout: Layout, ranges: np.ndarray, params: Params) -> np.ndarray:
    """Eq. 3 per segment: max(0, (d_m − max_k r̂_k)/2 − margin); d_m/2 when nothing is in range."""
    if layout.full and layout.rows:
        return np.maximum(0.0, (params.d_m - layout.max(ranges, 0.0)) / 2.0 - params.margin)
    out = np.full(len(layout), params.d_m / 2.0)
    if layout.rows:
        nearest = layout.max(ranges, 0.0)[layout.filled]
        out[layout.filled] = np.maximum(0.0, (params.d_m - nearest) / 2.0 - params.margin)
    return out


def applicable_bounds(params: Params, segs: Segments, corners: np.ndarray) -> np.ndarray:
    """The bound of `agents.steering.bound_for` per reading for the modes other than 'safe'."""
    layout = segs.layout
    applied = eq3_bounds(layout, segs.ranges, params)
    applied[~segs.leaders & ~layout.filled] = 0.0
    if params.bound == "corner-all":
        applied[corners] = math.inf
    elif params.bound == "corner":
        applied[corners & ~segs.leaders] = math.inf
    return applied


def safe_lengths(layout: Layout, v: np.ndarray, ranges: np.ndarray, x: np.ndarray, params: Params) -> np.ndarray:
    """Per segment, the largest s in [0, |v|] such that s·v/|v| is admissible for every neighbour of
    the segment (ball or disk): `agents.steering.safe_length` for every reading at once. The
    candidates (|v|, 0, each b_k and each hi_k within [0, |v|]) are tested against every neighbour
    of their own segment, and the largest admissible one is kept."""
    out = np.zeros(len(layout))
    if not layout.rows:
        return out
    length = norms(v)
    active = (length > 0.0) & layout.filled
    if not active.any():
        return out
    dim = v.shape[1]
    w = np.zeros_like(v)
    w[active] = v[active] / length[active, None]
    ball, disk = safe_radii(ranges, params, dim)
    centre = x / 2.0
    ahead = w[layout.seg]
    along = _dots(centre, ahead)
    across = centre - along[:, None] * ahead
    reach = disk * disk - _dots(across, across)
    chord = (disk >= 0.0) & (reach >= 0.0)
    root = np.sqrt(np.where(chord, reach, 0.0))
    lo = np.where(chord, along - root, math.inf)
    hi = np.where(chord, along + root, -math.inf)
    mine = active[layout.seg]
    owners = np.concatenate([np.flatnonzero(active), layout.seg[mine], layout.seg[mine]])
    values = np.concatenate([length[active], ball[mine], hi[mine]])
    keep = (values >= 0.0) & (values <= length[owners])
    owners, values = owners[keep], values[keep]
    item, row = _expand(layout, owners)
    candidate = values[item]
    inside = (candidate <= ball[row]) | ((candidate >= lo[row]) & (candidate <= hi[row]))
    admitted = np.bincount(item[~inside], minlength=len(values)) == 0
    np.maximum.at(out, owners[admitted], values[admitted])
    return out


def _desired(params: Params, segs: Segments) -> np.ndarray:
    layout = segs.layout
    desired = np.zeros((len(layout), segs.dim))
    followers = ~segs.leaders & layout.filled
    if params.cost == "gradient":
        desired[followers] = gradient_rows(layout, segs.ranges, segs.units, params)[followers]
    else:
        for b in np.flatnonzero(followers):
            lo = layout.starts[b]
            x = segs.x[lo:lo + layout.counts[b]]
            desired[b] = exact_target(x, params) if params.cost == "exact" else farthest_target(x)
    if segs.leaders.any():
        desired[segs.leaders] = leader_rows(segs.goals[segs.leaders], params)
    return desired


def _safe(params: Params, segs: Segments, desired: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mode 'safe': v = desired capped at v_max first (a disk is not star-shaped about 0, so capping
    after α could leave it), then α·v with α = safe_length / |v|; bound = α·|v|. With no neighbour:
    the leader's step limited to d_m/2 (eq. 3), a follower's to 0."""
    layout = segs.layout
    capped = desired if params.v_max is None else limit_rows(desired, params.v_max)
    full = norms(capped)
    steps = capped.copy()
    bounds = np.empty(len(layout))
    empty = ~layout.filled
    if empty.any():
        applied = np.where(segs.leaders[empty], params.d_m / 2.0, 0.0)
        steps[empty] = limit_rows(capped[empty], applied)
        bounds[empty] = np.minimum(applied, full[empty])
    allowed = safe_lengths(layout, capped, segs.ranges, segs.x, params)
    bounds[layout.filled] = allowed[layout.filled]
    scaled = layout.filled & (allowed != full)  # full == 0 → allowed == 0: never scaled
    steps[scaled] = capped[scaled] * (allowed[scaled] / full[scaled])[:, None]
    return steps, bounds


@dataclass(frozen=True, eq=False)
class Batch:
    """The decisions on B readings of one dimension, row b for reading b: the commanded steps
    (B, dim), the desired steps, the bounds that applied (see `agents.steering.Decision`), the
    corner flags (all False when they were not asked for and the mode does not need them) and
    the leader flags."""

    steps: np.ndarray
    desired: np.ndarray
    bounds: np.ndarray
    corners: np.ndarray
    leaders: np.ndarray


def solve(params: Params, segs: Segments, corners: bool = True) -> Batch:
    """Steer every segment: desired step, bound (eq. 3 / eq. 10, or 'safe'), v_max."""
    layout = segs.layout
    needed = corners or params.bound in ("corner", "corner-all")
    flags = corners_of(layout, segs.units, params) if needed else np.zeros(len(layout), dtype=bool)
    desired = _desired(params, segs)
    if params.bound == "safe":
        steps, bounds = _safe(params, segs, desired)
    else:
        bounds = applicable_bounds(params, segs, flags)
        steps = limit_rows(desired, bounds)
        if params.v_max is not None:
            steps = limit_rows(steps, params.v_max)
    return Batch(steps, desired, bounds, flags, segs.leaders)


# ---------------------------------------------------------------- entry points


def _grouped(readings: list[Reading]) -> tuple[dict[int, tuple], list[WireError | None]]:
    """Readings split by dimension into concatenated arrays, with their shape errors."""
    errors: list[WireError | None] = [None] * len(readings)
    parts: dict[int, tuple[list, list, list, list, list]] = {}
    for i, reading in enumerate(readings):
        try:
            ranges, bearings, goal, goal_error = _checked_shapes(reading)
        except WireError as exc:
            errors[i] = exc
            continue
        index, r, b, g, ge = parts.setdefault(reading.dim, ([], [], [], [], []))
        index.append(i)
        r.append(ranges)
        b.append(bearings)
        g.append(goal)
        ge.append(goal_error)
    return parts, errors


def _solved(params: Params, readings: list[Reading], corners: bool):
    """Per dimension, (indices into readings, Batch) of its well-formed readings; and every
    reading's error (None if well formed)."""
    parts, errors = _grouped(readings)
    results = []
    for dim, (index, ranges, bearings, goals, goal_errors) in parts.items():
        counts = np.fromiter((len(r) for r in ranges), dtype=np.int64, count=len(ranges))
        leaders = np.fromiter((g is not None for g in goals), dtype=bool, count=len(goals))
        goal_rows = np.zeros((len(goals), dim))
        for b in np.flatnonzero(leaders):
            goal_rows[b] = goals[b]
        segs, kept, errs = _valid(dim, counts, np.concatenate(ranges), np.concatenate(bearings), goal_rows,
                                  leaders, goal_errors)
        for i, error in zip(index, errs):
            errors[i] = error
        results.append((np.asarray(index)[kept], solve(params, segs, corners)))
    return results, errors


def steer_batch(params: Params, readings: list[Reading]) -> list[Decision | WireError]:
    """`agents.steering.steer` on every reading at once, in order: the Decision of each well-formed
    reading (bit-identical to steering it alone), and in place of a malformed one the WireError
    `steer` would raise for it (returned, not raised; the others are unaffected)."""
    results, errors = _solved(params, readings, corners=True)
    out: list = list(errors)
    for index, batch in results:
        steps, desired = list(batch.steps), list(batch.desired)
        bounds, corners, leaders = batch.bounds.tolist(), batch.corners.tolist(), batch.leaders.tolist()
        for j, i in enumerate(index.tolist()):
            out[i] = Decision(step=steps[j], desired=desired[j], bound=bounds[j], corner=corners[j], leader=leaders[j])
    return out


def steps_batch(params: Params, readings: list[Reading]) -> list[np.ndarray | WireError]:
    """The commanded step (dim,) of every reading, or its WireError, as `steer_batch` but without
    the corner flags when the bound mode does not need them (the steps are the same)."""
    results, errors = _solved(params, readings, corners=False)
    out: list = list(errors)
    for index, batch in results:
        for i, step in zip(index.tolist(), batch.steps):
            out[i] = step
    return out


def bounds_batch(params: Params, readings: list[Reading]) -> list[float | WireError]:
    """The bound of `agents.steering.bound_for` for every reading in a mode other than 'safe'
    (no desired step is computed), or its WireError."""
    if params.bound == "safe":
        raise ValueError("bounds_batch is for the modes strict, corner and corner-all; 'safe' has no scalar bound")
    parts, errors = _grouped(readings)
    out: list = list(errors)
    for dim, (index, ranges, bearings, goals, goal_errors) in parts.items():
        counts = np.fromiter((len(r) for r in ranges), dtype=np.int64, count=len(ranges))
        leaders = np.fromiter((g is not None for g in goals), dtype=bool, count=len(goals))
        segs, kept, errs = _valid(dim, counts, np.concatenate(ranges), np.concatenate(bearings),
                                  np.zeros((len(goals), dim)), leaders, goal_errors)
        for i, error in zip(index, errs):
            out[i] = error
        bounds = applicable_bounds(params, segs, corners_of(segs.layout, segs.units, params)).tolist()
        for j, i in enumerate(np.asarray(index)[kept].tolist()):
            out[i] = bounds[j]
    return out


def bounds_rows(params: Params, dim: int, counts: np.ndarray, ranges: np.ndarray, bearings: np.ndarray,
                leaders: np.ndarray) -> tuple[np.ndarray, list[WireError | None]]:
    """`bounds_batch` for B readings given as `steer_rows` takes them (their goals, which a bound
    does not use, taken as already checked): the bounds (B,), NaN where a reading is malformed, and
    each reading's WireError or None."""
    if params.bound == "safe":
        raise ValueError("bounds_rows is for the modes strict, corner and corner-all; 'safe' has no scalar bound")
    counts = np.asarray(counts, dtype=np.int64).reshape(-1)
    segs, kept, errors = _valid(dim, counts, np.asarray(ranges, dtype=float).reshape(-1),
                                np.asarray(bearings, dtype=float).reshape(-1, dim - 1), np.zeros((len(counts), dim)),
                                np.asarray(leaders, dtype=bool).reshape(-1), [None] * len(counts))
    bounds = np.full(len(counts), np.nan)
    if len(kept):
        bounds[kept] = applicable_bounds(params, segs, corners_of(segs.layout, segs.units, params))
    return bounds, errors


def steer_rows(params: Params, dim: int, counts: np.ndarray, ranges: np.ndarray, bearings: np.ndarray,
               goals: np.ndarray | None = None, leaders: np.ndarray | None = None, corners: bool = True) -> Batch:
    """Steer B readings given as concatenated arrays (as world.sensing.Observation holds them):
    reading b has rows sum(counts[:b]) : sum(counts[:b + 1]) of ranges (T,) and bearings
    (T, dim − 1), and the goal goals[b] (B, dim) if leaders[b]. The same arithmetic, bit for bit,
    as `steer_batch` on the corresponding Reading objects. Raises the WireError of the first
    malformed reading."""
    if dim not in (2, 3):
        raise WireError(Rejection.SCHEMA, f"reading dim must be 2 or 3, got {dim}")
    counts = np.asarray(counts, dtype=np.int64).reshape(-1)
    ranges = np.asarray(ranges, dtype=float).reshape(-1)
    bearings = np.asarray(bearings, dtype=float).reshape(len(ranges), dim - 1)
    if counts.sum() != len(ranges) or (counts < 0).any():
        raise ValueError(f"counts {counts.tolist()} do not cover {len(ranges)} rows")
    leaders = np.zeros(len(counts), dtype=bool) if leaders is None else np.asarray(leaders, dtype=bool).reshape(-1)
    goal_rows = np.zeros((len(counts), dim)) if goals is None else np.array(goals, dtype=float).reshape(len(counts), dim)
    goal_rows[~leaders] = 0.0
    goal_errors = [None if finite else WireError(Rejection.NON_FINITE, "goal holds NaN or inf")
                   for finite in (np.isfinite(goal_rows).all(axis=1) | ~leaders).tolist()]
    segs, kept, errors = _valid(dim, counts, ranges, bearings, goal_rows, leaders, goal_errors)
    for error in errors:
        if error is not None:
            raise error
    return solve(params, segs, corners)


def steps_rows(params: Params, dim: int, counts: np.ndarray, ranges: np.ndarray, bearings: np.ndarray,
               goals: np.ndarray, leaders: np.ndarray) -> tuple[np.ndarray, list[WireError | None]]:
    """The steps (B, dim) of B readings given as `steer_rows` takes them, bit for bit those of
    `steps_batch`; a malformed reading gets a zero row and its WireError in the list instead of
    raising (the goals are taken as already checked)."""
    counts = np.asarray(counts, dtype=np.int64).reshape(-1)
    segs, kept, errors = _valid(dim, counts, np.asarray(ranges, dtype=float).reshape(-1),
                                np.asarray(bearings, dtype=float).reshape(-1, dim - 1),
                                np.asarray(goals, dtype=float).reshape(len(counts), dim),
                                np.asarray(leaders, dtype=bool).reshape(-1), [None] * len(counts))
    steps = np.zeros((len(counts), dim))
    if len(kept):
        steps[kept] = solve(params, segs, corners=False).steps
    return steps, errors
