"""The scalar modes with the gradient cost in one compiled pass (the common case of `steer`):
desired step (eq. 14, or the leader's goal), the scalar bound (`tether.law.bounds.scalar`: eq. 3,
eq. 10) and v_max."""

from __future__ import annotations

import math

import numpy as np

from tether.compiled import compiled
from tether.law.bounds import _scalar
from tether.law.steps import _gradient, _leader_steps, _limit
from tether.params import Params
from tether.readings import Readings


@compiled
def _decide(offsets, ranges, units, goals, leaders, corners, d0, gain, speed, d_m, margin, mode, v_max):
    desired = _gradient(offsets, ranges, units, d0, gain)
    toward = _leader_steps(goals, speed)
    for s in range(len(offsets) - 1):
        if leaders[s]:
            desired[s] = toward[s]
    bounds = _scalar(offsets, ranges, leaders, corners, d_m, margin, mode)
    steps = _limit(desired, bounds)
    if v_max < math.inf:
        steps = _limit(steps, np.full(len(bounds), v_max))
    return steps, desired, bounds


def decide(
    readings: Readings, units: np.ndarray, corners: np.ndarray, params: Params, mode: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(steps, desired, bounds) of the scalar modes with the gradient cost, in one pass: each
    follower's desired step is eq. 14 (zero with no rows), the leader's its goal at leader_speed;
    the bound is `bounds.scalar`'s; the step is the desired one limited to the bound, then to
    v_max."""
    v_max = math.inf if params.v_max is None else float(params.v_max)
    return _decide(
        readings.offsets,
        readings.ranges,
        units,
        readings.goals,
        readings.leaders,
        corners,
        params.d0,
        params.gain,
        params.leader_speed,
        params.d_m,
        params.margin,
        mode,
        v_max,
    )
