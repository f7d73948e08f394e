"""Connectivity of the true state, tick by tick (Definition 2): links, components, λ2, breaks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
    count, _ = geometry.components(robots, pairs)
    broken = geometry.broken(robots, previous, pairs) if previous is not None else np.zeros((0, 2), np.int64)
    value = geometry.lambda2(robots, pairs) if with_lambda2 else float("nan")
    return Connectivity(tick, int(len(pairs)), count, broken, value, pairs)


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
