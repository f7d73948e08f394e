"""Connectivity of the true state, tick by tick (Definition 2): links, components, λ2, breaks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import connected_components

from tether import geometry


@dataclass(frozen=True, eq=False)
class Connectivity:
    tick: int
    links: int
    components: int
    broken: np.ndarray
    lambda2: float
    pairs: np.ndarray

    def to_json(self) -> dict:
        return {"tick": self.tick, "links": self.links, "components": self.components,
                "broken_links": self.broken.tolist(), "lambda2": self.lambda2}


def check(tick: int, positions: np.ndarray, d_max: float, previous: np.ndarray | None,
          with_lambda2: bool = True) -> Connectivity:
    """Check one tick; `previous` are the links of the tick before (None at the first)."""
    robots = len(positions)
    pairs = geometry.links(positions, d_max)
    count = int(connected_components(geometry.adjacency(robots, pairs), directed=False)[0]) if robots else 0
    broken = geometry.broken(robots, previous, pairs) if previous is not None else np.zeros((0, 2), np.int64)
    value = lambda2(robots, pairs, count) if with_lambda2 else float("nan")
    return Connectivity(tick, int(len(pairs)), count, broken, value, pairs)


def lambda2(robots: int, pairs: np.ndarray, components: int) -> float:
    """geometry.lambda2 without its second component search; small groups get their dense
    Laplacian straight from the pairs (no sparse matrices), large ones the sparse solver."""
    if robots < 2 or components > 1:
        return 0.0
    if robots > geometry.DENSE_LAMBDA2_MAX:
        return geometry.lambda2(robots, pairs)
    lap = np.zeros((robots, robots))
    i, j = pairs[:, 0], pairs[:, 1]
    lap[i, j] = lap[j, i] = -1.0
    lap[np.diag_indices(robots)] = np.bincount(pairs.ravel(), minlength=robots)
    return float(max(0.0, np.linalg.eigvalsh(lap)[1]))


@dataclass
class Tally:
    """Running totals over a run, the source of the summary's connectivity fields."""

    links_initial: int | None = None
    links_final: int | None = None
    link_breaks: int = 0
    disconnected_ticks: int = 0
    ticks_seen: int = 0
    max_components: int = 0

    def add(self, c: Connectivity) -> None:
        if self.links_initial is None:
            self.links_initial = c.links
        self.links_final = c.links
        self.link_breaks += len(c.broken)
        self.disconnected_ticks += int(c.components > 1)
        self.ticks_seen += 1
        self.max_components = max(self.max_components, c.components)

    def to_json(self) -> dict:
        return {"links_initial": self.links_initial, "links_final": self.links_final,
                "link_breaks": self.link_breaks, "disconnected_ticks": self.disconnected_ticks,
                "max_components": self.max_components}
