"""The whole system in one process, no bus: the reference the distributed run must reproduce and
the researcher's tool for sweeps. The same world model, law and connectivity check."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from tether import fused, law, laws
from tether.connectivity import Connectivity, Tally, check
from tether.model import initial, observation, regroup, setup, transition
from tether.model.course import arrived
from tether.model.group import Decision, tally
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
    members: list = field(default_factory=list)  # robots present, per tick (§VII's open group)
    decisions: list[Decision] = field(default_factory=list)  # every join and leave, applied or refused
    positions: np.ndarray | None = None
    tally: Tally = field(default_factory=Tally)
    travel: Travel | None = None
    wall_seconds: float = 0.0
    law: dict = field(default_factory=dict)  # the law's name, version and parameters
    faults: laws.Faults = field(default_factory=laws.Faults)  # the law's faults (its robots held)

    def trail(self) -> np.ndarray:
        """The positions of ticks 0 to `ticks` (ticks + 1, robots, dim; NaN for a robot not in the
        group), which `simulate(..., keep_positions=True)` keeps."""
        if self.positions is None:
            raise ValueError("the positions were not kept: simulate(..., keep_positions=True) keeps them")
        return self.positions

    def summary(self) -> dict:
        return {
            "robots": self.robots,
            "ticks": self.ticks,
            "seed": self.seed,
            **self.tally.to_json(),
            **(self.travel.to_json() if self.travel is not None else {}),
            "law": dict(self.law),
            **tally(self.robots, self.members[-1] if self.members else self.robots, self.decisions),
            "held_steps": 0,
            "rejected_messages": 0,
            **self.faults.to_json(),
            "reached": [{"tick": tick, "target": target.tolist()} for tick, target in self.reached],
            "group_changes": [d.to_json() for d in self.decisions],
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
    travel = Travel(scenario.robots)
    result = Result(scenario.robots, ticks, world.seed, travel=travel, law=scenario.law.describe())
    chosen = scenario.law
    trail: list | None = [] if keep_positions else None
    previous, leader = None, -1 if world.leader is None else world.leader
    reach = None if world.course is None else world.course.reach
    # the fused tick computes tether's own scalar modes, joins and leaves too (tether.fused)
    fast = fuse and chosen.builtin and fused.eligible(world.params, scenario.dim)
    started = time.perf_counter()
    regroups = scenario.request_ticks
    for _ in range(ticks + 1):
        if state.tick in regroups:  # the joins and leaves of this tick, at its start (§VII)
            joins, leaves, split = scenario.requests(state.tick)
            world, state, decided = regroup(world, state, joins, leaves, split, "scenario")
            result.decisions.extend(decided)
        if trail is not None:  # the state of this tick, as the world publishes it
            trail.append(_shown(state))
        c = check(
            state.tick,
            state.positions,
            world.params.d_max,
            previous,
            with_lambda2=bool(lambda2) and state.tick % int(lambda2) == 0,
            present=state.present,
        )
        previous = c.pairs
        result.tally.add(c)
        result.links.append(c.links)
        result.components.append(c.components)
        result.breaks.append(len(c.broken))
        travel.add(state.positions, leader, state.present)
        result.members.append(len(state.positions) if state.present is None else int(state.present.sum()))
        result.lags.append(travel.lag)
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
            if state.present is not None:  # a robot that left does not move (as transition's)
                positions[~state.present] = state.positions[~state.present]
            state = moved(world, state, positions)
            if corners:
                result.corners.append(count)
            continue
        readings = observation(world, state, c.pairs).readings
        if chosen.builtin:
            decisions = law.steer(world.params, readings, corners=corners)
            steps = decisions.steps
            if corners:
                result.corners.append(int(decisions.corners.sum()))
        else:
            steps, held, fault = laws.guarded(chosen, world.params, readings)
            if fault is not None:
                result.faults.add(fault, int(held.sum()))
        state = transition(world, state, steps)
    result.wall_seconds = time.perf_counter() - started
    if trail is not None:
        robots = max(len(rows) for rows in trail)
        pad = lambda rows: np.vstack([rows, np.full((robots - len(rows), rows.shape[1]), np.nan)])  # noqa: E731
        result.positions = np.stack([pad(rows) for rows in trail])
    return result


def _shown(state) -> np.ndarray:
    """The positions of a state for a trail: NaN for a robot not in the group."""
    if state.present is None:
        return state.positions.copy()
    return np.where(state.present[:, None], state.positions, np.nan)
