"""The desired steps (eq. 14, the leader's rule of §III) and the limit of a step to a length,
compiled with numba, per reading (`tether.law.rows`)."""

from __future__ import annotations

import numpy as np

from tether.compiled import compiled
from tether.law.rows import norm
from tether.params import Params
from tether.readings import Readings


@compiled
def _limit(v, length):
    out = v.copy()
    for i in range(v.shape[0]):
        length_i = norm(v[i])
        cap = length[i]
        if not length_i > cap:
            continue
        if cap <= 0.0:
            out[i, :] = 0.0
            continue
        scale = cap / length_i
        for k in range(v.shape[1]):
            out[i, k] = v[i, k] * scale
        while norm(out[i]) > cap:  # never longer than `cap` after rounding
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
        length = norm(goals[i])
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
