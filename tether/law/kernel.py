"""The law's arithmetic on ragged rows (`tether.readings.Readings`), compiled with numba: every
computation is a loop over one reading's rows (a segment), in the reading's own canonical order,
so no value of one reading enters the arithmetic of another and a robot's step is the same bit for
bit whether it is steered alone or among thousands, in whatever grouping and order. Sums run over
the rows in that order; there is no other implementation to differ from."""

from __future__ import annotations

import math

import numpy as np

from tether.compiled import compiled
from tether.params import Params
from tether.readings import Readings

JIT = dict(cache=True, nogil=True, error_model="numpy")  # (as tether.compiled)

# ---------------------------------------------------------------- rows and segments


@compiled
def _norms(v):
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        square = 0.0
        for k in range(v.shape[1]):
            square += v[i, k] * v[i, k]
        out[i] = math.sqrt(square)
    return out


def norms(v: np.ndarray) -> np.ndarray:
    """Euclidean length of each row of v (N, dim), always as √((v₀² + v₁²) + v₂²)."""
    return _norms(np.ascontiguousarray(v, dtype=np.float64))


@compiled
def _before(ranges, bearings, a, b):
    """Whether row a sorts before row b: by range, then by each bearing."""
    if ranges[a] != ranges[b]:
        return ranges[a] < ranges[b]
    for k in range(bearings.shape[1]):
        if bearings[a, k] != bearings[b, k]:
            return bearings[a, k] < bearings[b, k]
    return False


@compiled
def _canonical(offsets, ranges, bearings):
    """The permutation sorting each segment's rows by range, then bearings (insertion sort: a
    reading has tens of rows)."""
    order = np.arange(len(ranges))
    for s in range(len(offsets) - 1):
        for i in range(offsets[s] + 1, offsets[s + 1]):
            row = order[i]
            j = i - 1
            while j >= offsets[s] and _before(ranges, bearings, row, order[j]):
                order[j + 1] = order[j]
                j -= 1
            order[j + 1] = row
    return order


@compiled
def _ordered(offsets, ranges, bearings):
    order = _canonical(offsets, ranges, bearings)
    r, b = ranges[order], bearings[order]
    units = _units(b)
    x = np.empty_like(units)
    for i in range(len(r)):
        for k in range(units.shape[1]):
            x[i, k] = r[i] * units[i, k]
    return r, b, units, x


def ordered(readings: Readings) -> tuple[Readings, np.ndarray, np.ndarray]:
    """`canonical(readings)` with its rows' unit directions û and positions x̂ = r̂·û (T, dim), in
    one pass."""
    r, b, units, x = _ordered(readings.offsets, readings.ranges, readings.bearings)
    ordered_ = Readings.checked(readings.dim, readings.offsets, r, b, readings.goals, readings.leaders)
    return ordered_, units, x


def canonical(readings: Readings) -> Readings:
    """The readings with each one's rows sorted by range, then bearings: the order the law works
    in, so a step never depends on the order in which a sensor lists its neighbours."""
    if not len(readings.ranges):
        return readings
    order = _canonical(readings.offsets, readings.ranges, readings.bearings)
    return Readings.checked(  # (the same rows, in another order)
        readings.dim,
        readings.offsets,
        readings.ranges[order],
        readings.bearings[order],
        readings.goals,
        readings.leaders,
    )


@compiled
def _units(bearings):
    units = np.empty((bearings.shape[0], bearings.shape[1] + 1))
    for i in range(bearings.shape[0]):
        if bearings.shape[1] == 1:
            units[i, 0] = math.cos(bearings[i, 0])
            units[i, 1] = math.sin(bearings[i, 0])
        else:
            sine = math.sin(bearings[i, 1])
            units[i, 0] = sine * math.cos(bearings[i, 0])
            units[i, 1] = sine * math.sin(bearings[i, 0])
            units[i, 2] = math.cos(bearings[i, 1])
    return units


def unit_directions(bearings: np.ndarray) -> np.ndarray:
    """Unit vectors of bearings (T, dim − 1): 2D (cos θ, sin θ); 3D (sin θ cos φ, sin θ sin φ,
    cos θ) from columns [azimuth φ, zenith θ]."""
    return _units(np.ascontiguousarray(bearings, dtype=np.float64))


# ---------------------------------------------------------------- desired steps


@compiled
def _limit(v, length):
    out = v.copy()
    for i in range(v.shape[0]):
        square = 0.0
        for k in range(v.shape[1]):
            square += v[i, k] * v[i, k]
        norm = math.sqrt(square)
        cap = length[i]
        if not norm > cap:
            continue
        if cap <= 0.0:
            out[i, :] = 0.0
            continue
        scale = cap / norm
        for k in range(v.shape[1]):
            out[i, k] = v[i, k] * scale
        while True:  # never longer than `cap` after rounding
            square = 0.0
            for k in range(v.shape[1]):
                square += out[i, k] * out[i, k]
            if not math.sqrt(square) > cap:
                break
            for k in range(v.shape[1]):
                out[i, k] *= 1.0 - 2.0**-52
    return out


def limit(v: np.ndarray, length) -> np.ndarray:
    """Each row of v (N, dim) scaled down to its `length` (N,) or scalar if longer, never longer
    than it after rounding."""
    v = np.ascontiguousarray(v, dtype=np.float64)
    caps = np.full(len(v), float(length)) if np.ndim(length) == 0 else np.ascontiguousarray(length, dtype=np.float64)
    return _limit(v, caps)


@compiled
def _leader_steps(goals, speed):
    out = np.zeros_like(goals)
    for i in range(goals.shape[0]):
        square = 0.0
        for k in range(goals.shape[1]):
            square += goals[i, k] * goals[i, k]
        length = math.sqrt(square)
        if length != 0.0:
            for k in range(goals.shape[1]):
                out[i, k] = speed * goals[i, k] / length
    return out


def leader_steps(goals: np.ndarray, params: Params) -> np.ndarray:
    """The leader's desired step for each goal row (§III, rule 2): leader_speed · ĝ (zero for a zero goal)."""
    return _leader_steps(np.ascontiguousarray(goals, dtype=np.float64), params.leader_speed)


@compiled
def _gradient(offsets, ranges, units, d0, gain):
    out = np.zeros((len(offsets) - 1, units.shape[1]))
    for s in range(len(offsets) - 1):
        for i in range(offsets[s], offsets[s + 1]):
            weight = ranges[i] - d0
            for k in range(units.shape[1]):
                out[s, k] += weight * units[i, k]
        for k in range(units.shape[1]):
            out[s, k] *= 2.0 * gain
    return out


def gradient(readings: Readings, units: np.ndarray, params: Params) -> np.ndarray:
    """Eq. 14 per reading: v = 2γ Σ_k (r̂_k − d0) û_k (the sum in the reading's canonical order)."""
    return _gradient(readings.offsets, readings.ranges, units, params.d0, params.gain)


# ---------------------------------------------------------------- bounds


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


@compiled
def _safe_lengths(offsets, v, x, ball, disk, kept):
    """Per segment, the largest s in [0, |v|] with s·v/|v| admissible for every kept row: along
    the ray row k admits [0, ball_k] ∪ [lo_k, hi_k] (the chord of its disk), so the answer is |v|
    or some ball_k or hi_k, whichever is largest among the candidates every kept row admits."""
    out = np.zeros(len(offsets) - 1)
    dim = v.shape[1]
    for s in range(len(offsets) - 1):
        lo, hi = offsets[s], offsets[s + 1]
        square = 0.0
        for k in range(dim):
            square += v[s, k] * v[s, k]
        length = math.sqrt(square)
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
        length = 0.0
        for k in range(steps.shape[1]):
            length += steps[s, k] * steps[s, k]
        length = math.sqrt(length)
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


# ---------------------------------------------------------------- one pass


STRICT, CORNER, CORNER_ALL = 0, 1, 2
"""Codes of the scalar bound modes for `decide` (params.bound 'strict', 'corner', 'corner-all')."""


@compiled
def _decide(offsets, ranges, units, goals, leaders, corners, kept, d0, gain, speed, d_m, margin, mode, v_max):
    desired = _gradient(offsets, ranges, units, d0, gain)
    toward = _leader_steps(goals, speed)
    bounds = _eq3(offsets, ranges, kept, d_m, margin)
    for s in range(len(offsets) - 1):
        if leaders[s]:
            desired[s] = toward[s]
        elif offsets[s + 1] == offsets[s]:
            bounds[s] = 0.0  # (desired is 0 already)
        if corners[s] and (mode == CORNER_ALL or (mode == CORNER and not leaders[s])):
            bounds[s] = math.inf
    steps = _limit(desired, bounds)
    if v_max < math.inf:
        steps = _limit(steps, np.full(len(bounds), v_max))
    return steps, desired, bounds


def decide(
    readings: Readings,
    units: np.ndarray,
    corners: np.ndarray,
    params: Params,
    mode: int,
    kept: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(steps, desired, bounds) of the scalar modes with the gradient cost, in one pass: each
    follower's desired step is eq. 14 (zero with no rows), the leader's its goal at leader_speed;
    the bound is eq. 3 over the rows (or the `kept` ones), 0 for a follower with none, none (inf)
    for a corner follower in `corner` and for any corner in `corner-all` (eq. 10); the step is
    the desired one limited to the bound, then to v_max."""
    kept = np.ones(len(readings.ranges), dtype=np.bool_) if kept is None else kept
    v_max = math.inf if params.v_max is None else float(params.v_max)
    return _decide(
        readings.offsets,
        readings.ranges,
        units,
        readings.goals,
        readings.leaders,
        corners,
        kept,
        params.d0,
        params.gain,
        params.leader_speed,
        params.d_m,
        params.margin,
        mode,
        v_max,
    )


# ---------------------------------------------------------------- mode 'rng' (docs/rng-bound.md)


NONE, JOINT, BASIC = 0, 1, 2
"""Codes of the certificates of redundancy: keep every link, the joint worst case, the basic one."""


def direction_error(dim: int, angle_error: float) -> float:
    """δ = 2 asin(χ/2): the largest angle between a measured and the true direction (2D: Δθ)."""
    return 2.0 * math.asin(chord(dim, angle_error) / 2.0)


@compiled
def _angle(a, b):
    """∠(a, b) of unit rows a, b = atan2(|a × b|, a·b) (well conditioned near 0 and π, unlike acos)."""
    if a.shape[0] == 2:
        dot = a[0] * b[0] + a[1] * b[1]
        cross = abs(a[0] * b[1] - a[1] * b[0])
    else:
        dot = (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]
        c0, c1, c2 = a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]
        cross = math.sqrt((c0 * c0 + c1 * c1) + c2 * c2)
    return math.atan2(cross, dot)


@compiled
def _certify(offsets, ranges, units, x, leaders, leader, follower, dr, delta, chi, margin):
    """Per row, whether its robot keeps the link: no other row j of its reading certifies it
    redundant (Theorem R1 of docs/rng-bound.md). `leader`, `follower`: the certificate codes."""
    kept = np.ones(len(ranges), dtype=np.bool_)
    for s in range(len(offsets) - 1):
        code = leader if leaders[s] else follower
        if code == NONE:
            continue
        for k in range(offsets[s], offsets[s + 1]):
            low_k = ranges[k] - dr
            for j in range(offsets[s], offsets[s + 1]):
                if j == k or not ranges[j] + dr < low_k - margin:
                    continue
                if code == JOINT:
                    if not ranges[j] - dr > margin:
                        continue
                    wide = min(math.pi, _angle(units[j], units[k]) + 2.0 * delta)
                    if ranges[j] + dr + margin < 2.0 * low_k * math.cos(wide):
                        kept[k] = False
                        break
                else:
                    gap = 0.0
                    for c in range(x.shape[1]):
                        gap += (x[k, c] - x[j, c]) ** 2
                    e_j = dr + (ranges[j] + dr) * chi
                    e_k = dr + (ranges[k] + dr) * chi
                    if math.sqrt(gap) + e_j + e_k < low_k - margin:
                        kept[k] = False
                        break
    return kept


def certify(readings: Readings, units: np.ndarray, x: np.ndarray, params: Params) -> np.ndarray:
    """The links each robot keeps in mode 'rng' (T,): all but those some other row of its reading
    certifies redundant in the relative neighbourhood graph, beyond every sensing error (the
    leader by params.certificate, the followers by params.follower_certificate)."""
    codes = {"none": NONE, "joint": JOINT, "basic": BASIC}
    dim = readings.dim
    return _certify(
        readings.offsets,
        readings.ranges,
        units,
        x,
        readings.leaders,
        codes[params.certificate],
        codes[params.follower_certificate],
        params.range_error,
        direction_error(dim, params.angle_error),
        chord(dim, params.angle_error),
        params.margin,
    )


@compiled
def _cap_q(s, w, unit, r, dr, delta, radius, d_max):
    """max over r ∈ {r̂ − Δr, r̂ + Δr} ∩ [0, d_max] of q_r(s) = s² − r·s·cos(min(π, ∠(w, û) + δ)) + r²/4."""
    c = math.cos(min(math.pi, _angle(w, unit) + delta))
    worst = -math.inf
    for rr in (max(0.0, r - dr), min(d_max, r + dr)):
        worst = max(worst, s * s - rr * s * c + rr * rr / 4.0)
    return worst


@compiled
def _cap_lengths(offsets, v, ranges, units, kept, dr, delta, radius, d_max):
    """Per segment, the largest s in [0, |v|] with s·v/|v| in every kept row's cap (0 when none is):
    along the ray a row admits s ∈ [lo, hi] (the roots of q_r(s) = R² at both ends of r's range),
    so s = min(|v|, min hi) if that is ≥ max(lo, 0), then checked against q and shrunk by a
    relative 1e-12 at most four times if rounding put it outside; 0 otherwise."""
    out = np.zeros(len(offsets) - 1)
    dim = v.shape[1]
    for s in range(len(offsets) - 1):
        full = 0.0
        for c in range(dim):
            full += v[s, c] * v[s, c]
        full = math.sqrt(full)
        lo_s, hi_s = offsets[s], offsets[s + 1]
        if full == 0.0 or lo_s == hi_s:
            continue
        w = v[s] / full
        low, high = -math.inf, full
        for k in range(lo_s, hi_s):
            if not kept[k]:
                continue
            beta = min(math.pi, _angle(w, units[k]) + delta)
            cb, sb = math.cos(beta), math.sin(beta)
            for rr in (max(0.0, ranges[k] - dr), min(d_max, ranges[k] + dr)):
                disc = 4.0 * radius * radius - rr * rr * sb * sb
                if disc < 0.0:
                    low, high = math.inf, -math.inf
                    break
                root = math.sqrt(disc)
                low = max(low, (rr * cb - root) / 2.0)
                high = min(high, (rr * cb + root) / 2.0)
        length = high
        if not (length > 0.0 and length >= max(low, 0.0)):
            continue
        for _ in range(5):
            inside = True
            for k in range(lo_s, hi_s):
                if kept[k] and _cap_q(length, w, units[k], ranges[k], dr, delta, radius, d_max) > radius * radius:
                    inside = False
                    break
            if inside:
                out[s] = length
                break
            length *= 1.0 - 1e-12
    return out


def cap_lengths(readings: Readings, v: np.ndarray, units: np.ndarray, kept: np.ndarray, params: Params) -> np.ndarray:
    """Per reading, the longest admissible step along v under the `cap` rule over its kept rows: for
    each kept k, |s·ŵ − x/2| ≤ d_max/2 − margin for every true relative position x the reading allows
    (docs/rng-bound.md, Lemma R4)."""
    return _cap_lengths(
        readings.offsets, np.ascontiguousarray(v, dtype=np.float64), readings.ranges, units, kept,
        *_cap_constants(readings.dim, params),
    )  # fmt: skip


def _cap_constants(dim: int, params: Params) -> tuple[float, float, float, float]:
    """The cap rule's Δr, δ (the direction error), radius d_max/2 − margin and d_max."""
    return (
        params.range_error,
        direction_error(dim, params.angle_error),
        params.d_max / 2.0 - params.margin,
        params.d_max,
    )


@compiled
def _cap_admits(offsets, leaders, steps, ranges, units, kept, dr, delta, radius, d_max, alone_leader, tolerance):
    out = np.ones(len(offsets) - 1, dtype=np.bool_)
    dim = steps.shape[1]
    for s in range(len(offsets) - 1):
        length = 0.0
        for c in range(dim):
            length += steps[s, c] * steps[s, c]
        length = math.sqrt(length)
        lo, hi = offsets[s], offsets[s + 1]
        if lo == hi:
            out[s] = length <= (alone_leader if leaders[s] else 0.0) + tolerance
            continue
        if length == 0.0:
            continue
        w = steps[s] / length
        for k in range(lo, hi):
            if (
                kept[k]
                and not math.sqrt(max(0.0, _cap_q(length, w, units[k], ranges[k], dr, delta, radius, d_max)))
                <= radius + tolerance
            ):
                out[s] = False
                break
    return out


def cap_admits(
    readings: Readings, units: np.ndarray, kept: np.ndarray, steps: np.ndarray, params: Params, tolerance: float
) -> np.ndarray:
    """Per reading, whether its step lies in the cap of every kept row (√q ≤ d_max/2 − margin, with
    `tolerance`); a zero step always does; with no neighbour, a follower stays still and the
    leader obeys d_m/2 (eq. 3)."""
    return _cap_admits(
        readings.offsets, readings.leaders, np.ascontiguousarray(steps, dtype=np.float64), readings.ranges, units,
        kept, *_cap_constants(readings.dim, params), params.d_m / 2.0, tolerance,
    )  # fmt: skip
