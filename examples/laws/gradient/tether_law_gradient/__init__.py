"""A baseline for tether's laws: each follower follows the gradient of the spacing cost (the
paper's eq. 14, v = 2γ Σ_k (r̂_k − d0) û_k) with no bound on its step, only a speed cap; the
leader steps toward its goal at the leader's speed. Without eq. 3 nothing keeps a link: this law
breaks links, which is what it is for (a sweep's baseline)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tether.laws import law, positions
from tether.params import Params
from tether.readings import Readings


@dataclass(frozen=True)
class Gradient:
    """`speed`: the longest step a follower takes (the gradient is capped at it)."""

    speed: float = 0.3

    def __post_init__(self) -> None:
        if not self.speed > 0:
            raise ValueError(f"speed must be > 0, got {self.speed}")


def _cap(params: Params, own: Gradient) -> float:
    return max(own.speed, params.leader_speed)


@law(parameters=Gradient, speed_cap=_cap)
def gradient(readings: Readings, params: Params, own: Gradient) -> np.ndarray:
    """One step per reading (B, dim), in each robot's own body frame."""
    x = positions(readings)
    ranges = readings.ranges[:, None]
    units = np.divide(x, ranges, out=np.zeros_like(x), where=ranges > 0)
    weights = (readings.ranges - params.d0)[:, None] * units
    steps = np.zeros((len(readings), readings.dim))
    np.add.at(steps, readings.owners, 2.0 * params.gain * weights)
    lengths = np.linalg.norm(steps, axis=1)
    over = lengths > own.speed
    steps[over] *= (own.speed / lengths[over])[:, None]
    steps[readings.leaders] = params.leader_speed * readings.goals[readings.leaders]
    return steps
