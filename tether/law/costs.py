"""The exact minimisers of the paper's two costs (§III, §V), per reading: the nearest true
minimiser of the spacing cost (4) and the centre of the smallest enclosing ball (the max-distance
cost). Each runs on one reading's neighbour positions x̂ (M, dim), in body coordinates."""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np

_NEWTON_ITERATIONS = 200


def _rows(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] not in (2, 3):
        raise ValueError(f"expected an (M, 2) or (M, 3) array of neighbours, got shape {x.shape}")
    return x


def _lex_order(rows: np.ndarray) -> np.ndarray:
    """Indices sorting the rows lexicographically (column 0 first)."""
    return np.lexsort(rows.T[::-1]) if len(rows) else np.zeros(0, dtype=np.int64)


def spacing_cost(point: np.ndarray, x: np.ndarray, d0: float) -> float:
    """Cost (4): J(p) = Σ_k (‖p − x_k‖ − d0)²."""
    x = _rows(x)
    return float(((np.linalg.norm(np.asarray(point, dtype=float) - x, axis=1) - d0) ** 2).sum())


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
    minima = (
        (nearest > 1e-9 * scale)
        & (np.linalg.norm(grad, axis=1) <= 1e-7 * scale * len(x))
        & (curvature >= -1e-9 * len(x))
    )
    if not minima.any():
        minima = np.ones(len(ends), dtype=bool)
    best = float(cost[minima].min())
    ties = minima & (cost <= best + 1e-9 * (d0 * d0 + best))
    distance = np.where(ties, np.linalg.norm(ends, axis=1), np.inf)
    return ends[int(np.argmin(distance))]


def exact_target(x: np.ndarray, d0: float) -> np.ndarray:
    """Nearest true minimiser of cost (4) in body coordinates (§V): one neighbour → the point at d0
    on the line to it; two → midpoint if ≥ 2d0 apart, else the nearest symmetric point (2D) or
    nearest point of the bisector circle of radius √(d0² − (D/2)²) (3D); three or more → the global
    minimum among the solutions of (11), ties → nearest to the robot. No neighbours → the origin."""
    x = _rows(x)
    if len(x) == 0:
        return np.zeros(x.shape[1])
    x = x[_lex_order(x)]
    if len(x) == 1:
        return _one_neighbour(x[0], d0)
    if len(x) == 2:
        return _two_neighbours(x[0], x[1], d0)
    return _many_neighbours(x, d0)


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


def _move_to_front(
    points: np.ndarray, order: list[int], end: int, support: list[int], tol: float
) -> tuple[np.ndarray, float]:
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
