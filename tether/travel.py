"""How far the group travels with its leader (§VI, Figs. 4–5), tick by tick: the leader's path,
the path of the group's centroid, and the leader's distance from the centroid."""

from __future__ import annotations

import numpy as np

from tether.geometry import length


class Travel:
    """Running travel figures of a run's true states."""

    def __init__(self, robots: int):
        self.robots = robots
        self.last: tuple[np.ndarray, np.ndarray] | None = None  # the leader's position and the centroid
        self.leader_path = 0.0
        self.centroid_path = 0.0
        self.lag = 0.0
        self.max_lag = 0.0

    def add(self, positions: np.ndarray, leader: int) -> None:
        centroid = positions.mean(axis=0)
        mine = positions[leader] if leader >= 0 else centroid
        if self.last is not None:
            self.leader_path += length(mine - self.last[0])
            self.centroid_path += length(centroid - self.last[1])
        self.last = (mine.copy(), centroid)
        self.lag = length(mine - centroid) if leader >= 0 else 0.0
        self.max_lag = max(self.max_lag, self.lag)

    def to_json(self) -> dict:
        return {
            "leader_path": round(self.leader_path, 6),
            "centroid_path": round(self.centroid_path, 6),
            "leader_lag": round(self.lag, 6),
            "max_leader_lag": round(self.max_lag, 6),
        }
