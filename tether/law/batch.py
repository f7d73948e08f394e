"""The Local Steering Strategy (paper §III–§V) on a batch of readings: each robot's desired step
(leader: its goal; follower: eq. 14, the exact minimiser of (4), or the centre of the smallest
enclosing ball), then the bound of its mode (eq. 3, eq. 10, or the `safe` rule), then v_max. Each
reading is steered from itself alone, in its own body frame (robot at the origin, eq. 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tether.law import corner, costs
from tether.law.bounds import SCALAR, eq3, scalar
from tether.law.decide import decide
from tether.law.rngbound import cap_admits, cap_lengths, certify
from tether.law.rows import norms, ordered
from tether.law.safe import safe_admits, safe_lengths
from tether.law.steps import gradient, leader_steps, limit
from tether.params import Params
from tether.readings import Readings

TOLERANCE = 1e-9
"""Slack of `admissible` on every bound it checks."""


@dataclass(frozen=True, eq=False)
class Decisions:
    """The decisions on B readings, row b for reading b: the commanded `steps` (B, dim), the
    `desired` steps before the bound and v_max, the `bounds` that applied (inf where skipped; in
    mode 'safe' the length α·|v| allowed along the desired step), and the `corners` (eq. 9; all
    False unless asked for or needed by the mode)."""

    steps: np.ndarray
    desired: np.ndarray
    bounds: np.ndarray
    corners: np.ndarray


@dataclass(frozen=True, eq=False)
class _Neighbours:
    """Readings in canonical order with their unit directions û and positions x̂ = r̂·û (T, dim)."""

    readings: Readings
    units: np.ndarray
    x: np.ndarray


def _neighbours(readings: Readings) -> _Neighbours:
    return _Neighbours(*ordered(readings))


def _corners(params: Params, n: _Neighbours, wanted: bool) -> np.ndarray:
    if wanted or params.bound in ("corner", "corner-all"):
        return corner.corners(n.readings, n.units, params)
    return np.zeros(len(n.readings), dtype=bool)


def _desired(params: Params, n: _Neighbours) -> np.ndarray:
    readings = n.readings
    desired = np.zeros((len(readings), readings.dim))
    followers = ~readings.leaders & readings.filled
    if params.cost == "gradient":
        desired[followers] = gradient(readings, n.units, params)[followers]
    else:
        for b in np.flatnonzero(followers):
            lo = readings.starts[b]
            x = n.x[lo : lo + readings.counts[b]]
            desired[b] = costs.exact_target(x, params.d0) if params.cost == "exact" else costs.farthest_target(x)
    if readings.leaders.any():
        desired[readings.leaders] = leader_steps(readings.goals[readings.leaders], params)
    return desired


def _alone(params: Params, readings: Readings, bounds: np.ndarray) -> np.ndarray:
    """`bounds` with a follower that senses no one held still (its eq. 3 is d_m/2 with no row)."""
    bounds[~readings.leaders & ~readings.filled] = 0.0
    return bounds


def _safe(params: Params, n: _Neighbours, desired: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mode 'safe' (docs/safe-bound.md): v = desired capped at v_max first (a disk is not
    star-shaped about 0, so capping after α could leave it), then α·v with α = safe_length / |v|;
    bound = α·|v|. With no neighbour: the leader's step limited to d_m/2 (eq. 3), a follower's to 0."""
    readings = n.readings
    capped = desired if params.v_max is None else limit(desired, params.v_max)
    full = norms(capped)
    steps = capped.copy()
    bounds = np.empty(len(readings))
    empty = ~readings.filled
    if empty.any():
        applied = np.where(readings.leaders[empty], params.d_m / 2.0, 0.0)
        steps[empty] = limit(capped[empty], applied)
        bounds[empty] = np.minimum(applied, full[empty])
    allowed = safe_lengths(readings, capped, n.x, params)
    bounds[readings.filled] = allowed[readings.filled]
    scaled = readings.filled & (allowed != full)  # full == 0 → allowed == 0: never scaled
    steps[scaled] = capped[scaled] * (allowed[scaled] / full[scaled])[:, None]
    return steps, bounds


def _rng(params: Params, n: _Neighbours, desired: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mode 'rng' (docs/rng-bound.md): each robot keeps the links it cannot certify redundant in
    the relative neighbourhood graph, and bounds its step over those alone by params.step_rule
    (`cap`, `safe` or eq. 3); as in 'safe', the desired step is capped at v_max first. With no
    neighbour: the leader's step limited to d_m/2 (eq. 3), a follower's to 0."""
    readings = n.readings
    kept = certify(readings, n.units, n.x, params)
    capped = desired if params.v_max is None else limit(desired, params.v_max)
    full = norms(capped)
    if params.step_rule == "eq3":
        bounds = np.minimum(eq3(readings, params, kept), full)
    elif params.step_rule == "safe":
        bounds = safe_lengths(readings, capped, n.x, params, kept)
    else:
        bounds = cap_lengths(readings, capped, n.units, kept, params)
    empty = ~readings.filled
    bounds[empty] = np.minimum(np.where(readings.leaders[empty], params.d_m / 2.0, 0.0), full[empty])
    steps = capped.copy()
    scaled = bounds != full  # full == 0 → bound == 0: never scaled
    steps[scaled] = capped[scaled] * (bounds[scaled] / full[scaled])[:, None]
    return steps, bounds


def steer(params: Params, readings: Readings, corners: bool = False) -> Decisions:
    """Steer every reading: desired step, bound (eq. 3 / eq. 10, or 'safe'), v_max. With
    `corners`, the corner flags (eq. 9) are computed in every mode."""
    n = _neighbours(readings)
    flags = _corners(params, n, corners)
    if params.cost == "gradient" and params.bound in SCALAR:
        steps, desired, bounds = decide(n.readings, n.units, flags, params, SCALAR[params.bound])
        return Decisions(steps, desired, bounds, flags)
    desired = _desired(params, n)
    if params.bound == "safe":
        steps, bounds = _safe(params, n, desired)
    elif params.bound == "rng":
        steps, bounds = _rng(params, n, desired)
    else:
        bounds = scalar(n.readings, flags, params, SCALAR[params.bound])
        steps = limit(desired, bounds)
        if params.v_max is not None:
            steps = limit(steps, params.v_max)
    return Decisions(steps, desired, bounds, flags)


def admissible(params: Params, readings: Readings, steps: np.ndarray, tolerance: float = TOLERANCE) -> np.ndarray:
    """Per reading, whether its commanded step (B, dim) respects the bound its reading allows
    under params.bound (eq. 3, eq. 10, or the `safe` rule of ball or disk per neighbour), within
    `tolerance`: the monitor's audit. v_max is no part of the safety bound and is not checked."""
    steps = np.asarray(steps, dtype=float)
    if steps.shape != (len(readings), readings.dim):
        raise ValueError(f"steps of shape {steps.shape} for {len(readings)} {readings.dim}D readings")
    n = _neighbours(readings)
    if params.bound == "safe":
        return safe_admits(n.readings, n.x, steps, params, tolerance)
    if params.bound == "rng":
        kept = certify(n.readings, n.units, n.x, params)
        if params.step_rule == "cap":
            return cap_admits(n.readings, n.units, kept, steps, params, tolerance)
        if params.step_rule == "safe":
            return safe_admits(n.readings, n.x, steps, params, tolerance, kept)
        return norms(steps) <= _alone(params, n.readings, eq3(n.readings, params, kept)) + tolerance
    bounds = scalar(n.readings, _corners(params, n, False), params, SCALAR[params.bound])
    return norms(steps) <= bounds + tolerance
