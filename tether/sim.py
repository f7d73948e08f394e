"""The whole system in one process, no bus: the reference the distributed run must reproduce and
the researcher's tool for sweeps. The same world model, law and connectivity check."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from tether import fused, law
from tether.connectivity import Connectivity, Tally, check
from tether.model import initial, observation, setup, transition
from tether.model.course import arrived
from tether.model.world import moved
from tether.travel import Travel


@dataclass
class Result:
    robots: int
    ticks: int
    seed: int
    links: list = field(default_factory=list)
    components: list = field(default_factory=list)
    breaks: list = field(default_factory=list)
    corners: list = field(default_factory=list)
    lags: list = field(default_factory=list)  # the leader's distance from the centroid, per tick
    reached: list = field(default_factory=list)  # (tick, target) when the leader first came within reach
    headings: list = field(default_factory=list)  # the leader's heading in force each tick (world frame)
    positions: np.ndarray | None = None
    tally: Tally = field(default_factory=Tally)
    travel: Travel | None = None
    wall_seconds: float = 0.0

    def summary(self) -> dict:
        return {
            "robots": self.robots,
            "ticks": self.ticks,
            "seed": self.seed,
            **self.tally.to_json(),
            **(self.travel.to_json() if self.travel is not None else {}),
            "held_steps": 0,
            "rejected_messages": 0,
            "reached": [{"tick": tick, "target": target.tolist()} for tick, target in self.reached],
            "wall_seconds": round(self.wall_seconds, 3),
            "ticks_per_second": round(self.ticks / self.wall_seconds, 2) if self.wall_seconds else None,
        }


def simulate(
    scenario,
    ticks: int | None = None,
    seed: int | None = None,
    keep_positions: bool = False,
    lambda2: bool | int = False,
    on_tick: Callable[[Connectivity], None] | None = None,
    noise: str | None = None,
    corners: bool = False,
    fuse: bool = True,
) -> Result:
    """Run `ticks` steps; connectivity is checked on every state from tick 0 to tick `ticks`.
    `lambda2`: compute λ2 too, on every tick (True) or every n-th tick (n); `corners`: count the
    corner robots (eq. 9) of every tick in every mode. `fuse`: take the fused tick where it
    applies (`tether.fused`, the same trajectory bit for bit), else the composed one."""
    ticks = scenario.ticks if ticks is None else ticks
    world = setup(scenario, seed, noise)
    state = initial(scenario, world)
    result = Result(scenario.robots, ticks, world.seed, travel=Travel(scenario.robots))
    trail = [state.positions.copy()] if keep_positions else None
    previous, leader = None, -1 if world.leader is None else world.leader
    reach = None if world.course is None else world.course.reach
    fast = fuse and fused.eligible(world.params, scenario.dim)
    started = time.perf_counter()
    for _ in range(ticks + 1):
        c = check(
            state.tick,
            state.positions,
            world.params.d_max,
            previous,
            with_lambda2=bool(lambda2) and state.tick % int(lambda2) == 0,
        )
        previous = c.pairs
        result.tally.add(c)
        result.links.append(c.links)
        result.components.append(c.components)
        result.breaks.append(len(c.broken))
        result.travel.add(state.positions, leader)
        result.lags.append(result.travel.lag)
        if (
            reach is not None
            and state.target is not None
            and arrived(state.positions[leader], state.target, reach)
            and not (result.reached and np.array_equal(result.reached[-1][1], state.target))
        ):
            result.reached.append((state.tick, state.target.copy()))
        if on_tick is not None:
            on_tick(c)
        if state.tick == ticks:
            break
        if state.heading is not None:
            result.headings.append(state.heading)
        if fast:  # the same floats in two compiled calls (tether.fused)
            positions, count = fused.tick(world, state, c.pairs, corners)
            state = moved(world, state, positions)
        else:
            decisions = law.steer(world.params, observation(world, state, c.pairs).readings, corners=corners)
            count = int(decisions.corners.sum())
            state = transition(world, state, decisions.steps)
        if corners:
            result.corners.append(count)
        if trail is not None:
            trail.append(state.positions.copy())
    result.wall_seconds = time.perf_counter() - started
    if trail is not None:
        result.positions = np.stack(trail)
    return result
