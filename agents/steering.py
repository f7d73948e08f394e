"""The Local Steering Strategy (paper §III-§V) as pure functions of one robot's reading.

Everything is in the robot's body frame at the sampling time (robot at the origin, eq. 2),
deterministic, and independent of the order in which the reading lists the neighbours.
`steer` composes the pieces: desired step (leader: goal; follower: eq. 14, the exact minimiser
of (4), or the centre of the smallest enclosing ball), then the bound of eq. 3 / eq. 10, then v_max.
Mode 'safe' (docs/safe-bound.md) instead caps the desired step at v_max and takes the largest
fraction of it that lies, for every neighbour, in the ball of eq. 3 or in the midpoint disk.

`steer` is `agents.batch.steer_batch` on a batch of one, and the row-wise pieces here (eq. 14, the
leader's step, the 2D corner test, `limit`, `safe_length`) run the batch code on one reading, so
a robot's step is the same bit for bit however its reading is batched with others'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np
from scipy.optimize import nnls

from tether.errors import WireError
from tether.params import Params
from tether.wire.codec import Rejection
from tether.wire.messages import Reading

CORNER_SLACK = 1e-12
"""Radians by which a sector must beat 180° − Δθ (eq. 9): rounding never makes a robot a corner."""

_NEWTON_ITERATIONS = 200


@dataclass(frozen=True, eq=False)
class Decision:
    """One robot's answer to one reading: the commanded `step` (dim,), the `desired` step before
    the bound and v_max, the `bound` that applied (math.inf when skipped; in mode 'safe' the
    length α·|v| of the step allowed along the desired direction), and whether the robot found
    itself a `corner` (eq. 9) and the `leader` (its reading had a goal)."""

    step: np.ndarray
    desired: np.ndarray
    bound: float
    corner: bool
    leader: bool


# ---------------------------------------------------------------- reading → geometry


def _rows(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] not in (2, 3):
        raise ValueError(f"expected an (M, 2) or (M, 3) array of neighbours, got shape {x.shape}")
    return x


def _lex_order(rows: np.ndarray) -> np.ndarray:
    """Indices sorting the rows lexicographically (column 0 first)."""
    return np.lexsort(rows.T[::-1]) if len(rows) else np.zeros(0, dtype=np.int64)


def _validated(reading: Reading) -> tuple[np.ndarray, np.ndarray]:
    dim = reading.dim
    if dim not in (2, 3):
        raise WireError(Rejection.SCHEMA, f"reading dim must be 2 or 3, got {dim}")
    ranges = np.asarray(reading.ranges, dtype=float)
    if ranges.ndim != 1:
        raise WireError(Rejection.SCHEMA, f"ranges must be (M,), got shape {ranges.shape}")
    bearings = np.asarray(reading.bearings, dtype=float)
    if bearings.size != ranges.size * (dim - 1):
        raise WireError(Rejection.SCHEMA, f"bearings shape {bearings.shape} does not match {ranges.size} ranges in {dim}D")
    bearings = bearings.reshape(ranges.size, dim - 1)
    if not (np.isfinite(ranges).all() and np.isfinite(bearings).all()):
        raise WireError(Rejection.NON_FINITE, "reading holds NaN or inf")
    if (ranges < 0).any():
        raise WireError(Rejection.SCHEMA, "negative range")
    return ranges, bearings


def directions(bearings: np.ndarray, dim: int) -> np.ndarray:
    """Unit vectors of the measured bearings: 2D (cos θ, sin θ); 3D (sin θ cos φ, sin θ sin φ, cos θ)
    from columns [azimuth φ, zenith θ]."""
    bearings = np.asarray(bearings, dtype=float).reshape(-1, dim - 1)
    if dim == 2:
        theta = bearings[:, 0]
        return np.stack([np.cos(theta), np.sin(theta)], axis=1)
    phi, theta = bearings[:, 0], bearings[:, 1]
    return np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=1)


def relative_positions(reading: Reading) -> np.ndarray:
    """Measured neighbour positions x̂_k (M, dim) in the body frame (eq. 2), from polar/spherical readings."""
    ranges, bearings = _validated(reading)
    return ranges[:, None] * directions(bearings, reading.dim)


def _neighbours(reading: Reading) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ranges, unit directions, positions) in a canonical order (by range, then bearings)."""
    ranges, bearings = _validated(reading)
    order = np.lexsort(tuple(bearings.T[::-1]) + (ranges,)) if len(ranges) else np.zeros(0, dtype=np.int64)
    ranges, bearings = ranges[order], bearings[order]
    units = directions(bearings, reading.dim)
    return ranges, units, ranges[:, None] * units


# ---------------------------------------------------------------- desired steps


def gradient_step(x: np.ndarray, ranges: np.ndarray, params: Params, *, directions: np.ndarray | None = None) -> np.ndarray:
    """Eq. 14: v = 2γ Σ_k (r̂_k − d0) û_k with û_k = x̂_k / r̂_k.

    `directions` (the measured bearings' unit vectors, which are x̂_k / r̂_k) is used as û when
    given: it stays exact for tiny ranges and defined at r̂_k = 0. Without it, a neighbour at
    r̂_k = 0 has no direction and contributes nothing."""
    x = _rows(x)
    ranges = np.asarray(ranges, dtype=float).reshape(-1)
    if len(ranges) != len(x):
        raise ValueError(f"{len(x)} positions but {len(ranges)} ranges")
    if directions is not None:
        units = np.asarray(directions, dtype=float).reshape(x.shape)
    else:
        units = np.divide(x, ranges[:, None], out=np.zeros_like(x), where=(ranges > 0)[:, None])
    from agents import batch

    return batch.gradient_rows(batch.Layout([len(x)]), ranges, units, params)[0]


def spacing_cost(point: np.ndarray, x: np.ndarray, params: Params) -> float:
    """Cost (4): J(p) = Σ_k (‖p − x_k‖ − d0)²."""
    x = _rows(x)
    return float(((np.linalg.norm(np.asarray(point, dtype=float) - x, axis=1) - params.d0) ** 2).sum())


def _first_axis(dim: int) -> np.ndarray:
    axis = np.zeros(dim)
    axis[0] = 1.0
    return axis


def _one_neighbour(p: np.ndarray, d0: float) -> np.ndarray:
    """Nearest point of the sphere of radius d0 around p: on the line to p (§V)."""
    r = float(np.linalg.norm(p))
    if r == 0.0:
        return p + d0 * _first_axis(len(p))
    return p * (1.0 - d0 / r)


def _two_neighbours(p: np.ndarray, q: np.ndarray, d0: float) -> np.ndarray:
    """§V: midpoint if ‖p − q‖ ≥ 2d0, else the nearest of the two symmetric points (2D) or the
    nearest point of the circle in the bisector plane (3D). p ≤ q lexicographically."""
    mid = (p + q) * 0.5
    d = q - p
    gap = float(np.linalg.norm(d))
    if gap <= 1e-15 * max(float(np.linalg.norm(mid)), d0):
        return _one_neighbour(mid, d0)
    if gap >= 2.0 * d0:
        return mid
    height = math.sqrt(max(d0 * d0 - 0.25 * gap * gap, 0.0))
    axis = d / gap
    if len(p) == 2:
        normal = np.array([-axis[1], axis[0]])
        side = -1.0 if float(mid @ normal) > 0 else 1.0
        return mid + side * height * normal
    toward = -mid - float(-mid @ axis) * axis
    length = float(np.linalg.norm(toward))
    if length <= 1e-12 * max(float(np.linalg.norm(mid)), gap):
        least = np.zeros(3)
        least[int(np.argmin(np.abs(axis)))] = 1.0
        toward = least - float(least @ axis) * axis
        length = float(np.linalg.norm(toward))
    return mid + height * toward / length


def _derivatives(y: np.ndarray, x: np.ndarray, d0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For each candidate y (S, dim): J (4), ½∇J, ½∇²J (from (11), (13)) and the nearest-neighbour distance."""
    diff = y[:, None, :] - x[None, :, :]
    rho = np.linalg.norm(diff, axis=2)
    safe = rho > 0
    units = np.divide(diff, rho[:, :, None], out=np.zeros_like(diff), where=safe[:, :, None])
    excess = rho - d0
    cost = (excess**2).sum(axis=1)
    grad = np.einsum("sm,smd->sd", excess, units)
    curl = np.divide(excess, rho, out=np.zeros_like(rho), where=safe)
    hess = np.swapaxes(units * (1.0 - curl)[:, :, None], 1, 2) @ units
    hess = hess + curl.sum(axis=1)[:, None, None] * np.eye(y.shape[1])
    return cost, grad, hess, rho.min(axis=1)


def _descend(x: np.ndarray, starts: np.ndarray, d0: float, scale: float) -> np.ndarray:
    """Damped saddle-free Newton on J (4) from every start at once; returns the end points."""
    y = starts.copy()
    damping = np.full(len(y), 1e-3)
    cost, grad, hess, _ = _derivatives(y, x, d0)
    for _ in range(_NEWTON_ITERATIONS):
        values, vectors = np.linalg.eigh(hess)
        coeffs = np.einsum("sji,sj->si", vectors, grad) / (np.abs(values) + damping[:, None])
        delta = -np.einsum("sij,sj->si", vectors, coeffs)
        trial = y + delta
        t_cost, t_grad, t_hess, _ = _derivatives(trial, x, d0)
        better = t_cost < cost
        y = np.where(better[:, None], trial, y)
        cost = np.where(better, t_cost, cost)
        grad = np.where(better[:, None], t_grad, grad)
        hess = np.where(better[:, None, None], t_hess, hess)
        damping = np.where(better, np.maximum(damping * 0.2, 1e-15), damping * 10.0)
        moving = np.linalg.norm(delta, axis=1) > 1e-15 * scale
        if not (moving & (damping < 1e12)).any():
            break
    return y


def _many_neighbours(x: np.ndarray, d0: float) -> np.ndarray:
    """Global minimiser of (4) for M ≥ 3: solve (11) from deterministic starts, keep the minima
    (nearest-neighbour distance > 0, gradient ≈ 0, Hessian PSD), take the least J, ties → nearest origin."""
    dim = x.shape[1]
    scale = max(d0, float(np.abs(x).max()))
    centroid = x.mean(axis=0)
    toward = np.array([_one_neighbour(p, d0) for p in x])
    spread = x - centroid
    norms = np.linalg.norm(spread, axis=1)
    outward_units = np.where(norms[:, None] > 0, spread / np.where(norms > 0, norms, 1.0)[:, None], _first_axis(dim))
    starts = np.vstack([np.zeros((1, dim)), centroid[None, :], toward, x + d0 * outward_units])
    ends = _descend(x, starts, d0, scale)
    cost, grad, hess, nearest = _derivatives(ends, x, d0)
    curvature = np.linalg.eigvalsh(hess)[:, 0]
    minima = (nearest > 1e-9 * scale) & (np.linalg.norm(grad, axis=1) <= 1e-7 * scale * len(x)) & (curvature >= -1e-9 * len(x))
    if not minima.any():
        minima = np.ones(len(ends), dtype=bool)
    best = float(cost[minima].min())
    ties = minima & (cost <= best + 1e-9 * (d0 * d0 + best))
    distance = np.where(ties, np.linalg.norm(ends, axis=1), np.inf)
    return ends[int(np.argmin(distance))]


def exact_target(x: np.ndarray, params: Params) -> np.ndarray:
    """Nearest true minimiser of cost (4) in body coordinates (§V): one neighbour → the point at d0
    on the line to it; two → midpoint if ≥ 2d0 apart, else the nearest symmetric point (2D) or
    nearest point of the bisector circle of radius √(d0² − (D/2)²) (3D); three or more → the global
    minimum among the solutions of (11), ties → nearest to the robot. No neighbours → the origin."""
    x = _rows(x)
    if len(x) == 0:
        return np.zeros(x.shape[1])
    x = x[_lex_order(x)]
    if len(x) == 1:
        return _one_neighbour(x[0], params.d0)
    if len(x) == 2:
        return _two_neighbours(x[0], x[1], params.d0)
    return _many_neighbours(x, params.d0)


def _circumball(support: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Ball through every support point, centred in their affine hull; None if they are affinely dependent."""
    base = support[0]
    if len(support) == 1:
        return base.copy(), 0.0
    span = support[1:] - base
    singular = np.linalg.svd(span, compute_uv=False)
    if singular[-1] <= 1e-10 * singular[0]:
        return None
    gram = span @ span.T
    weights = np.linalg.solve(2.0 * gram, np.diag(gram))
    centre = base + weights @ span
    return centre, float(np.linalg.norm(support - centre, axis=1).max())


def _ball_on(support: np.ndarray, tol: float) -> tuple[np.ndarray, float]:
    """Smallest ball with the support points on its boundary; if none exists (degenerate support
    under rounding), the smallest ball through a non-degenerate subset that encloses them all."""
    ball = _circumball(support)
    if ball is not None:
        return ball
    best: tuple[np.ndarray, float] | None = None
    for size in range(len(support) - 1, 0, -1):
        for subset in combinations(range(len(support)), size):
            candidate = _circumball(support[list(subset)])
            if candidate is None:
                continue
            centre, radius = candidate
            if np.linalg.norm(support - centre, axis=1).max() <= radius + tol and (best is None or radius < best[1]):
                best = candidate
    if best is None:
        raise ArithmeticError(f"no enclosing ball for support {support.tolist()}")
    return best


def _move_to_front(points: np.ndarray, order: list[int], end: int, support: list[int], tol: float) -> tuple[np.ndarray, float]:
    """Welzl's move-to-front miniball (Gärtner 1999) of points[order[:end]] with `support` on the boundary."""
    dim = points.shape[1]
    if support:
        centre, radius = _ball_on(points[support], tol)
    else:
        centre, radius = np.zeros(dim), -math.inf
    if len(support) == dim + 1:
        return centre, radius
    for i in range(end):
        index = order[i]
        if radius >= 0 and float(np.linalg.norm(points[index] - centre)) <= radius + tol:
            continue
        centre, radius = _move_to_front(points, order, i, support + [index], tol)
        order.insert(0, order.pop(i))
    return centre, radius


def farthest_target(x: np.ndarray) -> np.ndarray:
    """Minimiser of J = max_k ‖p − x_k‖ (§III): the centre of the smallest enclosing circle (2D) /
    sphere (3D), by exact move-to-front Welzl over the distinct points, farthest from the centroid
    first. No neighbours → the origin."""
    x = _rows(x)
    if len(x) == 0:
        return np.zeros(x.shape[1])
    points = np.unique(x, axis=0)
    if len(points) == 1:
        return points[0].copy()
    tol = 1e-12 * max(1.0, float(np.abs(points - points[0]).max()))
    reach = np.linalg.norm(points - points.mean(axis=0), axis=1)
    order = [int(i) for i in np.lexsort(tuple(points.T[::-1]) + (-reach,))]
    centre, radius = _move_to_front(points, order, len(order), [], tol)
    for _ in range(len(points)):
        outside = np.linalg.norm(points - centre, axis=1) - radius
        worst = int(np.argmax(outside))
        if outside[worst] <= tol:
            break
        order.insert(0, order.pop(order.index(worst)))
        centre, radius = _move_to_front(points, order, len(order), [], tol)
    return centre


def leader_step(goal: np.ndarray, params: Params) -> np.ndarray:
    """The leader's desired step (§III, rule 2): v = leader_speed · ĝ (zero for a zero goal)."""
    from agents import batch

    return batch.leader_rows(np.asarray(goal, dtype=float).reshape(1, -1), params)[0]


# ---------------------------------------------------------------- corner test and bounds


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


def apex_angle(x: np.ndarray) -> float:
    """Apex angle (radians) of the narrowest sector (2D) / cone (3D) at the robot holding every
    neighbour direction. 2D: 2π minus the largest circular gap of the sorted angles (the exact form
    of max θ − min θ in eq. 9). 3D (our generalisation of eq. 9): 2α with cos α = max_{|c|=1} min_k c·û_k;
    π when no open hemisphere holds them. A neighbour at the origin gives π (no direction); none gives 0."""
    x = _rows(x)
    if len(x) == 0:
        return 0.0
    from agents import batch

    if x.shape[1] == 2:
        return float(batch.apex_2d(batch.Layout([len(x)]), x)[0])
    return batch.cone_apex(x)


def is_corner(x: np.ndarray, params: Params) -> bool:
    """Definition 4 / eq. 9: all neighbour directions fit in a sector (2D) or cone (3D) of apex
    angle < 180° − Δθ (by CORNER_SLACK). A single neighbour is a corner; no neighbours is not.
    (`agents.batch.corners_of`: in 3D a screen proves clear non-corners before the cone program of
    `apex_angle` decides the rest; the answer is the program's.)"""
    from agents import batch

    x = _rows(x)
    if len(x) == 0:
        return False
    return bool(batch.corners_of(batch.Layout([len(x)]), x, params)[0])


def bound(ranges: np.ndarray, params: Params) -> float:
    """Eq. 3: b = max(0, (d_m − max_k r̂_k)/2 − margin); d_m/2 when nothing is in range."""
    ranges = np.asarray(ranges, dtype=float).reshape(-1)
    if len(ranges) == 0:
        return params.d_m / 2.0
    return max(0.0, (params.d_m - float(ranges.max())) / 2.0 - params.margin)


def bound_for(params: Params, reading: Reading) -> float:
    """The bound on |step| for this reading under params.bound: 'strict' → eq. 3 for all; 'corner' →
    inf for corner followers (eq. 10), eq. 3 for the leader; 'corner-all' → inf for any corner
    (literal eq. 10). A follower with nothing in range must stay still: 0. 'safe' → the length
    α·|v| of the step `steer` allows along its desired step v (capped at v_max); its real rule
    is the per-neighbour set test of `admissible`, not a scalar bound."""
    if params.bound == "safe":
        return steer(params, reading).bound
    from agents import batch

    result = batch.bounds_batch(params, [reading])[0]
    if isinstance(result, WireError):
        raise result
    return result


# ---------------------------------------------------------------- mode 'safe' (docs/safe-bound.md)


def chord_bound(dim: int, angle_error: float) -> float:
    """χ = sup |û − u| over measured vs true unit directions with every angle error ≤ Δθ (radians).
    2D: 2 sin(Δθ/2). 3D (independent azimuth and zenith errors, each ≤ Δθ): the exact worst case
    2 sin(Δθ/2)·√(1 + cos²(Δθ/2)), attained near the equator (docs/safe-bound.md, eq. S2); it is
    below the looser 2 sin Δθ whenever Δθ < 109.47°."""
    half = angle_error / 2.0
    if dim == 2:
        return 2.0 * math.sin(half)
    return 2.0 * math.sin(half) * math.sqrt(1.0 + math.cos(half) ** 2)


def position_error(ranges: np.ndarray, params: Params, dim: int) -> np.ndarray:
    """e_k = Δr + (r̂_k + Δr)·χ ≥ |x̂_k − x_k| (eq. S1): the error of a measured relative position."""
    ranges = np.asarray(ranges, dtype=float).reshape(-1)
    return params.range_error + (ranges + params.range_error) * chord_bound(dim, params.angle_error)


def safe_radii(ranges: np.ndarray, params: Params, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Per neighbour, the radius of the ball |v| ≤ max(0, (d_m − r̂_k)/2 − margin) (eq. 3 for k alone)
    and of the disk |v − x̂_k/2| ≤ (d_max − e_k)/2 − margin (negative: no disk)."""
    ranges = np.asarray(ranges, dtype=float).reshape(-1)
    ball = np.maximum(0.0, (params.d_m - ranges) / 2.0 - params.margin)
    disk = (params.d_max - position_error(ranges, params, dim)) / 2.0 - params.margin
    return ball, disk


def safe_length(v: np.ndarray, ranges: np.ndarray, x: np.ndarray, params: Params) -> float:
    """The largest s in [0, |v|] such that s·v/|v| is admissible for every neighbour (ball or disk).

    Along the ray, neighbour k admits s ∈ [0, b_k] ∪ [lo_k, hi_k] (the disk's chord, possibly empty
    or away from 0), so the admissible set is a finite union of closed intervals whose maximum is
    |v| or an upper end b_k / hi_k: every candidate is tested for membership and the largest kept
    (0 is always admissible since b_k ≥ 0). It need not be connected to 0: only the end position
    of a discrete step matters, and by convexity of each pair's safe ball (docs/safe-bound.md) the
    straight path to any admissible point is safe too."""
    from agents import batch

    v = np.asarray(v, dtype=float).reshape(1, -1)
    ranges = np.asarray(ranges, dtype=float).reshape(-1)
    x = np.asarray(x, dtype=float).reshape(len(ranges), v.shape[1])
    return float(batch.safe_lengths(batch.Layout([len(ranges)]), v, ranges, x, params)[0])


def limit(v: np.ndarray, length: float) -> np.ndarray:
    """v scaled down to `length` if it is longer (never longer than `length` after rounding)."""
    from agents import batch

    v = np.asarray(v, dtype=float)
    return batch.limit_rows(v.reshape(1, -1), float(length))[0].reshape(v.shape)


def steer(params: Params, reading: Reading) -> Decision:
    """The Local Steering Strategy for one reading: the leader (reading with a goal) heads for the
    goal, a follower for its cost's target (eq. 14, minimiser of (4), or of max-distance); the step
    is then scaled to bound_for (eq. 3 / eq. 10) and to v_max if set. Mode 'safe': the desired
    step capped at v_max, then scaled by the largest admissible α ∈ [0, 1] (`safe_length`); with no
    neighbour, the leader's step obeys d_m/2 (eq. 3) and a follower's is zero.
    Raises WireError for a malformed reading. The batch of one of `agents.batch.steer_batch`."""
    from agents import batch

    result = batch.steer_batch(params, [reading])[0]
    if isinstance(result, WireError):
        raise result
    return result


def admissible(params: Params, reading: Reading, step: np.ndarray, tolerance: float = 1e-9) -> bool:
    """Whether `step` respects the bound that applies to this reading under params.bound
    (eq. 3, or its corner relaxation eq. 10): the monitor's audit of a commanded step.
    'safe': for every neighbour k, |step| ≤ ball_k or |step − x̂_k/2| ≤ disk_k (`safe_radii`), each
    with `tolerance`; with no neighbour, a follower must stay still and a leader obeys d_m/2 (eq. 3).
    `v_max` is not part of the safety bound and is not checked here."""
    if params.bound != "safe":
        return float(np.linalg.norm(step)) <= bound_for(params, reading) + tolerance
    ranges, _, x = _neighbours(reading)
    step = np.asarray(step, dtype=float).reshape(-1)
    if step.shape != (reading.dim,):
        raise ValueError(f"step must have shape ({reading.dim},), got {step.shape}")
    length = float(np.linalg.norm(step))
    if len(ranges) == 0:
        return length <= (bound(ranges, params) if reading.goal is not None else 0.0) + tolerance
    ball, disk = safe_radii(ranges, params, reading.dim)
    off = np.linalg.norm(step[None, :] - x / 2.0, axis=1)
    return bool(((length <= ball + tolerance) | (off <= disk + tolerance)).all())
