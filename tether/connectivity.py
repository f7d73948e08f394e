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
        return {
            "tick": self.tick,
            "links": self.links,
            "components": self.components,
            "broken_links": self.broken.tolist(),
            "lambda2": self.lambda2,
        }


SMALL = geometry.DENSE_LAMBDA2_MAX
"""Groups up to this size get components and λ2 from one dense eigendecomposition of their
Laplacian (the multiplicity of eigenvalue 0 is the number of components); larger ones count
components with geometry.component_count, and use geometry.lambda2 for λ2."""
EVERY_TICK_UP_TO = 128


def lambda2_every(robots: int) -> int:
    """Default cadence of λ2 (the one check whose cost grows faster than N): every tick up to
    EVERY_TICK_UP_TO robots, every 10th tick above. Links, components and breaks: every tick."""
    return 1 if robots <= EVERY_TICK_UP_TO else 10


def check(
    tick: int,
    positions: np.ndarray,
    d_max: float,
    previous: np.ndarray | None,
    with_lambda2: bool = True,
    present: np.ndarray | None = None,
) -> Connectivity:
    """Check one tick; `previous` are the links of the tick before (None at the first). Without
    `with_lambda2`, λ2 is NaN (not computed). `present`: the robots in the group (None: all; §VII's
    open group): links, components and λ2 are over them, in robot indices, and a link of a robot
    that left is not a break."""
    if present is not None and not present.all():
        return _check_present(tick, positions, d_max, previous, with_lambda2, present)
    robots = len(positions)
    pairs, broken, count = geometry.graph(positions, d_max, previous)
    if with_lambda2 and 1 < robots <= SMALL:
        count, value = _spectrum(robots, pairs)
    else:
        value = (0.0 if count > 1 else geometry.lambda2(robots, pairs)) if with_lambda2 else float("nan")
    return Connectivity(tick, len(pairs), count, broken, value, pairs)


def _check_present(tick, positions, d_max, previous, with_lambda2, present) -> Connectivity:
    kept = np.flatnonzero(present)
    inner = check(tick, positions[kept], d_max, None, with_lambda2)
    pairs = kept[inner.pairs].reshape(-1, 2)
    broken = np.zeros((0, 2), np.int64)
    if previous is not None:
        staying = previous[(previous < len(present)).all(axis=1)]
        staying = staying[present[staying].all(axis=1)]
        broken = geometry.broken(len(positions), staying, pairs)
    return Connectivity(tick, inner.links, inner.components, broken, inner.lambda2, pairs)


def _spectrum(robots: int, pairs: np.ndarray) -> tuple[int, float]:
    lap = np.zeros((robots, robots))
    i, j = pairs[:, 0], pairs[:, 1]
    lap[i, j] = lap[j, i] = -1.0
    lap[np.diag_indices(robots)] = np.bincount(pairs.ravel(), minlength=robots)
    values = np.linalg.eigvalsh(lap)
    count = int((values < 1e-9 * max(1.0, float(values[-1]))).sum())
    return count, (float(max(0.0, values[1])) if count == 1 else 0.0)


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
        return {
            "links_initial": self.links_initial,
            "links_final": self.links_final,
            "link_breaks": self.link_breaks,
            "disconnected_ticks": self.disconnected_ticks,
            "max_components": self.max_components,
        }
