"""Mode 'rng' (ours, docs/rng-bound.md), compiled with numba: the certificates that a link is
redundant in the relative neighbourhood graph beyond every sensing error (Theorem R1), and the
`cap` step rule over the links a robot keeps (Lemma R4), with its audit."""

from __future__ import annotations

import math

import numpy as np

from tether.compiled import compiled
from tether.law.bounds import chord
from tether.law.rows import norm
from tether.params import Params
from tether.readings import Readings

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
    for s in range(len(offsets) - 1):
        full = norm(v[s])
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
    for s in range(len(offsets) - 1):
        length = norm(steps[s])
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
