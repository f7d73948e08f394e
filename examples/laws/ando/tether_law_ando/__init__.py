"""The convergence rule of H. Ando, Y. Oasa, I. Suzuki and M. Yamashita, "Distributed memoryless
point convergence algorithm for mobile robots with limited visibility", IEEE Trans. Robotics and
Automation 15(5), 1999, written from the paper.

Each robot R sees the robots within its visibility distance V. It computes the centre C of the
smallest enclosing circle of itself and the robots it sees, and moves toward C, but never so far
that it might leave, for any visible robot R_j at distance d_j, the disk of diameter V centred at
the midpoint of R and R_j (if both stay in that disk they still see each other). With θ_j the
angle between RC and RR_j, the move toward C is limited to

    l_j = (d_j / 2) cos θ_j + sqrt((V / 2)^2 − ((d_j / 2) sin θ_j)^2)

and the step is min(|RC|, min_j l_j) along RC. The paper's rule has no leader; here the leader
heads for its goal at the leader's speed under the same limits (so it keeps its links too), and
V is the robots' d_m = d_max − Δr (a robot seen at d_m or nearer is within d_max)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tether.laws import enclosing_centre, law, positions
from tether.params import Params
from tether.readings import Readings


@dataclass(frozen=True)
class Ando:
    """`visibility`: V (0: the robots' d_m); `speed`: the longest step (0: no cap but the rule's)."""

    visibility: float = 0.0
    speed: float = 0.0

    def __post_init__(self) -> None:
        if self.visibility < 0 or self.speed < 0:
            raise ValueError("visibility and speed must be >= 0")


def _cap(params: Params, own: Ando) -> float | None:
    return own.speed or None


def limit(x: np.ndarray, direction: np.ndarray, visibility: float) -> float:
    """min_j l_j: how far R (at the origin) may move along the unit `direction` and stay in every
    disk of diameter V about its midpoint with a neighbour at x_j."""
    d = np.linalg.norm(x, axis=1)
    cos = np.clip((x @ direction) / np.where(d > 0, d, 1.0), -1.0, 1.0)
    sin2 = np.clip(1.0 - cos * cos, 0.0, 1.0)
    half = d / 2.0
    inside = np.clip((visibility / 2.0) ** 2 - half * half * sin2, 0.0, None)
    return float(np.min(half * cos + np.sqrt(inside), initial=math.inf))


@law(parameters=Ando, speed_cap=_cap)
def ando(readings: Readings, params: Params, own: Ando) -> np.ndarray:
    """One step per reading (B, dim), in each robot's own body frame."""
    visibility = own.visibility or params.d_m
    x = positions(readings)
    steps = np.zeros((len(readings), readings.dim))
    for b in range(len(readings)):
        lo, hi = readings.offsets[b], readings.offsets[b + 1]
        if readings.leaders[b]:
            goal = params.leader_speed * readings.goals[b]
        elif hi > lo:
            goal = enclosing_centre(np.vstack([np.zeros(readings.dim), x[lo:hi]]))
        else:
            continue  # a robot that sees no one stays where it is
        length = float(np.linalg.norm(goal))
        if length == 0.0:
            continue
        direction = goal / length
        allowed = min(length, limit(x[lo:hi], direction, visibility))
        if own.speed:
            allowed = min(allowed, own.speed)
        steps[b] = max(allowed, 0.0) * direction
    return steps
