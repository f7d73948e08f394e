"""A plain-loop reference of the Local Steering Strategy, written from the paper (§III–§V) and
docs/safe-bound.md, not from `tether.law`: one reading at a time, Python floats and the math
module, loops over the neighbours. It is slow and obvious on purpose, so that `tether.law` (ragged
segments, reduceat, screens, a least-distance program) is compared with something other than itself.

What it computes, per reading (robot at the origin of its body frame, neighbour k at measured
range r̂_k along the measured unit direction û_k, x̂_k = r̂_k·û_k):

- desired step: a leader's is leader_speed·ĝ (zero for a zero goal), whatever the cost (§III rule
  2); a follower's is eq. 14, 2γ Σ (r̂_k − d0) û_k, for cost 'gradient', or the exact minimisers of
  §V ('exact', cost (4)) and §III ('farthest', the smallest enclosing ball); a follower with nothing
  in range desires nothing.
- corner (Definition 4, eq. 9): 2D, 2π minus the largest circular gap of the sorted bearings
  < 180° − Δθ; 3D, the apex 2α of the narrowest cone about the directions, cos α = the distance
  from the origin to the convex hull of the û_k when the origin is outside it (brute force over
  the hull's faces of ≤ 3 directions), < 180° − Δθ. No neighbour: no corner.
- 'rng' (the cap rule, docs/rng-bound.md): the rows no other row certifies redundant are kept
  (the leader by params.certificate, the others by params.follower_certificate), and the step is
  the longest along v that every kept row's cap admits; as 'safe', alone d_m/2 (leader) or 0.
- bound: eq. 3, max(0, (d_m − max r̂)/2 − margin), d_m/2 with nothing in range; a follower with
  nothing in range is held at 0; 'corner' frees corner followers (eq. 10), 'corner-all' every
  corner; then v_max. 'safe': v capped at v_max, then the largest admissible length along it among
  |v|, the balls' radii b_k and the disks' far chord ends hi_k (ball |p| ≤ b_k or disk
  |p − x̂_k/2| ≤ ρ_k for every neighbour k).

The exact and farthest minimisers reuse `tether.law.costs.exact_target` / `farthest_target`: they
are per-reading functions of x̂ already (and pinned by their own closed-form tests,
test_law_costs.py); only their inputs, x̂ of the reading, are computed here."""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from tether.law import costs  # exact / farthest minimisers only: see the module docstring
from tether.params import Params
from tether.readings import Readings

SLACK = 1e-12
"""Absolute slack of the reference's own ball / disk test of a candidate length in mode 'safe'
(a candidate hi_k lies on neighbour k's circle only up to rounding)."""

# ---------------------------------------------------------------- vectors as tuples


def dot(a, b) -> float:
    return sum(p * q for p, q in zip(a, b))


def length(v) -> float:
    return math.sqrt(dot(v, v))


def scale(v, s: float) -> tuple:
    return tuple(s * c for c in v)


def minus(a, b) -> tuple:
    return tuple(p - q for p, q in zip(a, b))


def limit(v, cap: float) -> tuple:
    """v shortened to `cap` if longer (to zero for cap ≤ 0)."""
    size = length(v)
    if size <= cap:
        return tuple(v)
    if cap <= 0.0:
        return tuple(0.0 for _ in v)
    return scale(v, cap / size)


# ---------------------------------------------------------------- one reading


@dataclass(frozen=True)
class Reading:
    dim: int
    ranges: tuple
    bearings: tuple  # of tuples (θ,) in 2D, (φ, θ) in 3D
    goal: tuple
    leader: bool

    @property
    def units(self) -> list[tuple]:
        return [direction(self.dim, b) for b in self.bearings]

    @property
    def positions(self) -> list[tuple]:
        return [scale(u, r) for r, u in zip(self.ranges, self.units)]


def direction(dim: int, bearing) -> tuple:
    """2D (cos θ, sin θ); 3D (sin θ cos φ, sin θ sin φ, cos θ) for bearing (φ, θ)."""
    if dim == 2:
        (theta,) = bearing
        return (math.cos(theta), math.sin(theta))
    phi, theta = bearing
    return (math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta))


def readings_of(readings: Readings) -> list[Reading]:
    """The batch as plain per-reading tuples (the only place the reference reads a batch)."""
    out = []
    for b in range(len(readings)):
        lo, hi = int(readings.offsets[b]), int(readings.offsets[b + 1])
        out.append(
            Reading(
                readings.dim,
                tuple(float(r) for r in readings.ranges[lo:hi]),
                tuple(tuple(float(a) for a in row) for row in readings.bearings[lo:hi]),
                tuple(float(g) for g in readings.goals[b]),
                bool(readings.leaders[b]),
            )
        )
    return out


# ---------------------------------------------------------------- desired steps (§III, §V)


def leader_step(params: Params, goal) -> tuple:
    size = length(goal)
    if size == 0.0:
        return tuple(0.0 for _ in goal)
    return scale(goal, params.leader_speed / size)


def gradient(params: Params, reading: Reading) -> tuple:
    """Eq. 14: 2γ Σ_k (r̂_k − d0) û_k."""
    total = [0.0] * reading.dim
    for r, u in zip(reading.ranges, reading.units):
        for i in range(reading.dim):
            total[i] += (r - params.d0) * u[i]
    return tuple(2.0 * params.gain * c for c in total)


def desired(params: Params, reading: Reading) -> tuple:
    if reading.leader:
        return leader_step(params, reading.goal)
    if not reading.ranges:
        return tuple(0.0 for _ in range(reading.dim))
    if params.cost == "gradient":
        return gradient(params, reading)
    x = np.array(reading.positions, dtype=float)
    target = costs.exact_target(x, params.d0) if params.cost == "exact" else costs.farthest_target(x)
    return tuple(float(c) for c in target)


# ---------------------------------------------------------------- eq. 3


def eq3(params: Params, ranges) -> float:
    if not ranges:
        return params.d_m / 2.0
    return max(0.0, (params.d_m - max(ranges)) / 2.0 - params.margin)


# ---------------------------------------------------------------- corners (Definition 4, eq. 9)


def apex_2d(bearings) -> float:
    """2π minus the largest circular gap between the sorted bearings (0 for one bearing)."""
    angles = sorted(theta % (2.0 * math.pi) for (theta,) in bearings)
    gaps = [b - a for a, b in zip(angles, angles[1:])]
    gaps.append(2.0 * math.pi - (angles[-1] - angles[0]))
    return 2.0 * math.pi - max(gaps)


def _nearest_on_face(face: list[tuple]) -> tuple | None:
    """The point of the affine hull of 1–3 points nearest the origin, if it lies in their simplex
    (all barycentric weights ≥ 0) and the points are affinely independent; else None."""
    if len(face) == 1:
        return face[0]
    base = face[0]
    span = [minus(p, base) for p in face[1:]]
    if len(span) == 1:
        (d,) = span
        dd = dot(d, d)
        if dd == 0.0:
            return None
        t = -dot(base, d) / dd
        return tuple(b + t * c for b, c in zip(base, d)) if 0.0 <= t <= 1.0 else None
    d1, d2 = span
    a11, a12, a22 = dot(d1, d1), dot(d1, d2), dot(d2, d2)
    det = a11 * a22 - a12 * a12
    if det <= 1e-14 * a11 * a22:
        return None  # (nearly) collinear: its segments cover it
    r1, r2 = -dot(base, d1), -dot(base, d2)
    s, t = (r1 * a22 - r2 * a12) / det, (a11 * r2 - a12 * r1) / det
    if s < 0.0 or t < 0.0 or s + t > 1.0:
        return None
    return tuple(b + s * c + t * e for b, c, e in zip(base, d1, d2))


def cone_cosine(units: list[tuple]) -> float:
    """cos α = max over unit c of min_k c·û_k, by brute force: when the origin is outside the hull
    of the directions, the maximum is at c = p/|p| for p the hull's point nearest the origin, and
    p is the nearest point of some face of ≤ 3 directions; every face's candidate gives a lower
    bound min_k û_k·p/|p|, so the largest is cos α. ≤ 0 means no open hemisphere's cone is narrower
    than 180° (−1 when no candidate exists: the origin is in the hull)."""
    best = -1.0
    for size in (1, 2, 3):
        for face in combinations(units, size):
            p = _nearest_on_face(list(face))
            if p is None or length(p) == 0.0:
                continue
            c = scale(p, 1.0 / length(p))
            best = max(best, min(dot(c, u) for u in units))
    return best


def apex_3d(units: list[tuple]) -> float:
    cosine = cone_cosine(units)
    return math.pi if cosine <= 0.0 else 2.0 * math.acos(min(cosine, 1.0))


def apex(reading: Reading) -> float:
    """The apex angle of eq. 9 (nan with no neighbour)."""
    if not reading.ranges:
        return math.nan
    return apex_2d(reading.bearings) if reading.dim == 2 else apex_3d(reading.units)


def threshold(params: Params) -> float:
    """180° − Δθ, as in eq. 9 (no slack: the tests skip apexes this close to it)."""
    return math.pi - math.radians(params.angle_error_deg)


def is_corner(params: Params, reading: Reading) -> bool:
    return bool(reading.ranges) and apex(reading) < threshold(params)


def bound(params: Params, reading: Reading, corner: bool) -> float:
    """The bound in modes strict / corner / corner-all (eq. 3, eq. 10)."""
    if not reading.ranges and not reading.leader:
        return 0.0
    if corner and (params.bound == "corner-all" or (params.bound == "corner" and not reading.leader)):
        return math.inf
    return eq3(params, reading.ranges)


# ---------------------------------------------------------------- mode 'safe' (docs/safe-bound.md)


def chord(dim: int, angle_error: float) -> float:
    """Eq. S2: 2 sin(Δθ/2) in 2D, 2 sin(Δθ/2)·√(1 + cos²(Δθ/2)) in 3D."""
    half = math.sin(angle_error / 2.0)
    if dim == 2:
        return 2.0 * half
    return 2.0 * half * math.sqrt(1.0 + math.cos(angle_error / 2.0) ** 2)


def radii(params: Params, dim: int, r: float) -> tuple[float, float]:
    """(ball b_k, disk ρ_k) for a neighbour at measured range r: b_k = max(0, (d_m − r)/2 − margin),
    ρ_k = (d_max − e_k)/2 − margin with e_k = Δr + (r + Δr)·χ (eq. S1)."""
    error = params.range_error + (r + params.range_error) * chord(dim, params.angle_error)
    return max(0.0, (params.d_m - r) / 2.0 - params.margin), (params.d_max - error) / 2.0 - params.margin


def safe_admits(params: Params, reading: Reading, step, tolerance: float) -> bool:
    """The audit of mode 'safe': ball or disk for every neighbour; alone, d_m/2 (leader) or 0."""
    size = length(step)
    if not reading.ranges:
        return size <= (params.d_m / 2.0 if reading.leader else 0.0) + tolerance
    for r, x in zip(reading.ranges, reading.positions):
        ball, disk = radii(params, reading.dim, r)
        if not (size <= ball + tolerance or length(minus(step, scale(x, 0.5))) <= disk + tolerance):
            return False
    return True


def safe(params: Params, reading: Reading, v) -> tuple[tuple, float]:
    """(step, allowed length) of mode 'safe' for the desired step v."""
    if params.v_max is not None:
        v = limit(v, params.v_max)
    full = length(v)
    if not reading.ranges:
        cap = params.d_m / 2.0 if reading.leader else 0.0
        return limit(v, cap), min(cap, full)
    if full == 0.0:
        return tuple(v), 0.0
    w = scale(v, 1.0 / full)
    neighbours = [(radii(params, reading.dim, r), scale(x, 0.5)) for r, x in zip(reading.ranges, reading.positions)]
    candidates = [full]
    for (ball, disk), centre in neighbours:
        candidates.append(ball)
        if disk >= 0.0:
            along = dot(w, centre)
            across = minus(centre, scale(w, along))
            reach = disk * disk - dot(across, across)
            if reach >= 0.0:
                candidates.append(along + math.sqrt(reach))
    best = 0.0
    for s in candidates:
        if not 0.0 <= s <= full or s <= best:
            continue
        point = scale(w, s)
        if all(
            s <= ball + SLACK or length(minus(point, centre)) <= disk + SLACK for (ball, disk), centre in neighbours
        ):
            best = s
    return (tuple(v) if best == full else scale(v, best / full)), best


# ---------------------------------------------------------------- mode 'rng' (docs/rng-bound.md)


def direction_error(dim: int, angle_error: float) -> float:
    """δ: the largest angle between a measured and a true direction, 2 asin(χ/2)."""
    return 2.0 * math.asin(chord(dim, angle_error) / 2.0)


def angle_between(a, b) -> float:
    """The angle between unit vectors a and b, from the cross product's length and the dot product."""
    if len(a) == 2:
        cross = abs(a[0] * b[1] - a[1] * b[0])
    else:
        cross = length((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]))
    return math.atan2(cross, dot(a, b))


def certified(params: Params, reading: Reading, j: int, k: int, certificate: str) -> bool:
    """Whether row j proves row k's link redundant (Theorem R1): the true j is then strictly closer
    to both the robot and k than k is to the robot."""
    dr, m = params.range_error, params.margin
    rj, rk = reading.ranges[j], reading.ranges[k]
    if certificate == "none" or j == k or not rj + dr < rk - dr - m:
        return False
    if certificate == "joint":
        wide = min(
            math.pi,
            angle_between(reading.units[j], reading.units[k]) + 2.0 * direction_error(reading.dim, params.angle_error),
        )
        return rj - dr > m and rj + dr + m < 2.0 * (rk - dr) * math.cos(wide)
    chi = chord(reading.dim, params.angle_error)
    e_j, e_k = dr + (rj + dr) * chi, dr + (rk + dr) * chi
    return length(minus(reading.positions[k], reading.positions[j])) + e_j + e_k < rk - dr - m


def kept(params: Params, reading: Reading) -> list[bool]:
    certificate = params.certificate if reading.leader else params.follower_certificate
    rows = range(len(reading.ranges))
    return [not any(certified(params, reading, j, k, certificate) for j in rows) for k in rows]


def cap_q(params: Params, dim: int, step, unit, r: float) -> float:
    """max over the true ranges r ∈ [r̂ − Δr, r̂ + Δr] ∩ [0, d_max] (its ends) of |step − x/2|² at
    the worst direction x/|x| within δ of û, the farthest from the step (Lemma R4)."""
    size = length(step)
    c = math.cos(
        min(
            math.pi,
            (angle_between(scale(step, 1.0 / size), unit) if size else 0.0) + direction_error(dim, params.angle_error),
        )
    )
    ends = (max(0.0, r - params.range_error), min(params.d_max, r + params.range_error))
    return max(size * size - t * size * c + t * t / 4.0 for t in ends)


def rng_admits(params: Params, reading: Reading, step, tolerance: float) -> bool:
    size = length(step)
    if not reading.ranges:
        return size <= (params.d_m / 2.0 if reading.leader else 0.0) + tolerance
    radius = params.d_max / 2.0 - params.margin
    return size == 0.0 or all(
        math.sqrt(max(0.0, cap_q(params, reading.dim, step, u, r))) <= radius + tolerance
        for u, r, keep in zip(reading.units, reading.ranges, kept(params, reading))
        if keep
    )


def rng(params: Params, reading: Reading, v) -> tuple[tuple, float]:
    """(step, allowed length) of mode 'rng' with the cap rule: v capped at v_max, then the largest
    length s ≤ |v| whose step s·v̂ every kept neighbour's cap admits, among |v| and each kept
    neighbour's far roots of q_r(s) = R²; 0 if none."""
    if params.v_max is not None:
        v = limit(v, params.v_max)
    full = length(v)
    if not reading.ranges:
        cap = params.d_m / 2.0 if reading.leader else 0.0
        return limit(v, cap), min(cap, full)
    if full == 0.0:
        return tuple(v), 0.0
    w, radius = scale(v, 1.0 / full), params.d_max / 2.0 - params.margin
    mine = [(u, r) for u, r, keep in zip(reading.units, reading.ranges, kept(params, reading)) if keep]
    delta = direction_error(reading.dim, params.angle_error)
    candidates = [full]
    for u, r in mine:
        beta = min(math.pi, angle_between(w, u) + delta)
        for t in (max(0.0, r - params.range_error), min(params.d_max, r + params.range_error)):
            disc = 4.0 * radius * radius - t * t * math.sin(beta) ** 2
            if disc >= 0.0:
                candidates.append((t * math.cos(beta) + math.sqrt(disc)) / 2.0)
    best = 0.0
    for s in candidates:
        if (
            0.0 < s <= full
            and s > best
            and all(
                math.sqrt(max(0.0, cap_q(params, reading.dim, scale(w, s), u, r))) <= radius + SLACK for u, r in mine
            )
        ):
            best = s
    return (tuple(v) if best == full else scale(v, best / full)), best


# ---------------------------------------------------------------- the strategy


@dataclass(frozen=True)
class Decision:
    step: tuple
    desired: tuple
    bound: float
    corner: bool
    apex: float


def steer_one(params: Params, reading: Reading) -> Decision:
    angle = apex(reading)
    corner = bool(reading.ranges) and angle < threshold(params)
    wish = desired(params, reading)
    if params.bound == "safe":
        step, allowed = safe(params, reading, wish)
    elif params.bound == "rng":
        step, allowed = rng(params, reading, wish)
    else:
        allowed = bound(params, reading, corner)
        step = limit(wish, allowed)
        if params.v_max is not None:
            step = limit(step, params.v_max)
    return Decision(step, wish, allowed, corner, angle)


def steer(params: Params, readings: Readings) -> list[Decision]:
    return [steer_one(params, reading) for reading in readings_of(readings)]


def admissible_one(params: Params, reading: Reading, step, tolerance: float) -> bool:
    if params.bound == "safe":
        return safe_admits(params, reading, step, tolerance)
    if params.bound == "rng":
        return rng_admits(params, reading, step, tolerance)
    return length(step) <= bound(params, reading, is_corner(params, reading)) + tolerance


def admissible(params: Params, readings: Readings, steps, tolerance: float = 1e-9) -> list[bool]:
    return [
        admissible_one(params, reading, tuple(float(c) for c in step), tolerance)
        for reading, step in zip(readings_of(readings), np.asarray(steps, dtype=float))
    ]


def audit_margin(params: Params, reading: Reading, step, tolerance: float = 0.0) -> float:
    """The distance of the step from the nearest edge of the audit's conditions at `tolerance`
    (|step| against the bound, or against a ball's radius, |step − x̂_k/2| against a disk's
    radius, each plus the tolerance): a verdict this close to an edge may flip with rounding alone."""
    size = length(step)
    if params.bound == "rng":
        if not reading.ranges or size == 0.0:
            return abs(size - (params.d_m / 2.0 if reading.leader and not reading.ranges else 0.0) - tolerance)
        radius = params.d_max / 2.0 - params.margin
        return min(
            abs(math.sqrt(max(0.0, cap_q(params, reading.dim, step, u, r))) - radius - tolerance)
            for u, r, keep in zip(reading.units, reading.ranges, kept(params, reading))
            if keep
        )
    if params.bound != "safe":
        return abs(size - bound(params, reading, is_corner(params, reading)) - tolerance)
    if not reading.ranges:
        return abs(size - (params.d_m / 2.0 if reading.leader else 0.0) - tolerance)
    edges = []
    for r, x in zip(reading.ranges, reading.positions):
        ball, disk = radii(params, reading.dim, r)
        edges.append(abs(size - ball - tolerance))
        edges.append(abs(length(minus(step, scale(x, 0.5))) - disk - tolerance))
    return min(edges)
