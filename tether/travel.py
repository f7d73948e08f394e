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

    def add(self, positions: np.ndarray, leader: int, present: np.ndarray | None = None) -> None:
        """One state; `present`: the robots in the group, over which the centroid is (None: all)."""
        kept = positions if present is None else positions[present]
        centroid = np.add.reduce(kept, axis=0) / len(kept)  # mean(axis=0)'s float64, without its overhead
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


FOLLOW_ANGLE = 25.0
"""Degrees within which the centroid's displacement must point along the leader's heading over the
last quarter of a leg for the group to have followed that leg."""
FOLLOW_SHARE = 0.7
"""The least share of the leader's path there that the centroid must cover along that heading."""
MIN_LEG = 50
"""Ticks a leg (a stretch of constant heading, cut by turns and wall reflections) must last to be judged."""


def legs(headings: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) of each stretch of constant leader heading (headings (T, dim), per tick)."""
    out, start = [], 0
    for tick in range(1, len(headings) + 1):
        if tick == len(headings) or not np.array_equal(headings[tick], headings[start]):
            out.append((start, tick))
            start = tick
    return out


def followed(leader: np.ndarray, centroid: np.ndarray, headings: np.ndarray) -> list[dict]:
    """Per leg of at least MIN_LEG ticks (leader and centroid positions (T + 1, dim), the heading of
    each tick (T, dim)): over its last quarter, the angle between the centroid's displacement and the
    heading, the share of the leader's path the centroid covered along it, and whether the group
    followed (within FOLLOW_ANGLE, at least FOLLOW_SHARE)."""
    out = []
    for start, end in legs(headings):
        if end - start < MIN_LEG:
            continue
        begin = end - (end - start) // 4
        moved = centroid[end] - centroid[begin]
        heading = headings[start] / max(length(headings[start]), 1e-300)
        path = float(np.linalg.norm(np.diff(leader[begin : end + 1], axis=0), axis=1).sum())
        size = length(moved)
        angle = float(np.degrees(np.arccos(np.clip(moved @ heading / size, -1.0, 1.0)))) if size else 180.0
        share = float(moved @ heading / path) if path else 0.0
        out.append(
            {
                "start": start,
                "end": end,
                "angle": round(angle, 2),
                "share": round(share, 3),
                "followed": bool(angle <= FOLLOW_ANGLE and share >= FOLLOW_SHARE),
            }
        )
    return out
