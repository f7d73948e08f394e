"""The world as pure functions of explicit state (Gymnasium functional style): `initial`,
`observation`, `transition`. The world owns the true positions; robots only ever see readings."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tether import rng as streams
from tether.model.course import Course, next_heading, toward
from tether.model.sensing import Observation, body_frames, observe, to_body, to_world
from tether.params import Params


@dataclass(frozen=True, eq=False)
class Setup:
    """What stays fixed during a run: parameters, each robot's body frame, the leader's course."""

    params: Params
    frames: np.ndarray
    leader: int | None
    course: Course | None
    seed: int
    noise: str = "uniform"


@dataclass(frozen=True, eq=False)
class WorldState:
    """True state before the step of `tick`; `heading` is the leader's course in force this tick
    (zero once it has reached its target), `target` the location it heads for (None: a heading)."""

    tick: int
    positions: np.ndarray
    heading: np.ndarray | None
    target: np.ndarray | None = None


def setup(scenario, seed: int | None = None, noise: str | None = None) -> Setup:
    """Fixed parts of a run; `noise` overrides the scenario's (see world.sensing.errors)."""
    seed = scenario.seed if seed is None else seed
    frames = body_frames(scenario.robots, scenario.dim, scenario.body_frames, streams.stream(seed, streams.FRAMES))
    course = Course.from_scenario(scenario) if scenario.leader is not None else None
    return Setup(scenario.params, frames, scenario.leader, course, seed, noise or scenario.noise)


def initial(
    scenario,
    world: Setup,
    tick: int = 0,
    positions: np.ndarray | None = None,
    heading: np.ndarray | None = None,
    target: np.ndarray | None = None,
) -> WorldState:
    """State at `tick` (0, or a resumed tick with its logged positions, the previous heading and
    target)."""
    positions = np.array(scenario.positions if positions is None else positions, dtype=float)
    if world.course is None:
        return WorldState(tick, positions, None)
    previous = world.course.heading if heading is None else np.asarray(heading, dtype=float)
    aim = world.course.target if tick == 0 and target is None else target
    return WorldState(tick, positions, *next_heading(world.course, tick, positions[world.leader], previous, aim))


def retarget(world: Setup, state: WorldState, target: np.ndarray) -> WorldState:
    """The state with a new target set at the start of its tick (a live target): the leader heads
    for it during this tick. `target` is checked already (`tether.model.course.check_target`)."""
    if world.course is None or world.leader is None:
        raise ValueError("a target needs a leader")
    heading = toward(world.course, state.positions[world.leader], target)  # as a target scheduled for this tick
    return WorldState(state.tick, state.positions, heading, target)


def observation(world: Setup, state: WorldState, pairs: np.ndarray | None = None) -> Observation:
    """Every robot's reading of this tick; the leader's alone carries its goal in body frame.
    `pairs`: the links of `state.positions` if known already (`tether.geometry.links`'s)."""
    robots, dim = state.positions.shape
    goals, leaders = np.zeros((robots, dim)), np.zeros(robots, dtype=bool)
    if world.leader is not None and state.heading is not None:
        goals[world.leader] = to_body(world.frames[world.leader][None], state.heading[None])[0]
        leaders[world.leader] = True
    return observe(
        state.positions,
        world.frames,
        world.params,
        streams.sensing(world.seed, state.tick),
        pairs=pairs,
        noise=world.noise,
        goals=goals,
        leaders=leaders,
    )


def transition(world: Setup, state: WorldState, steps: np.ndarray) -> WorldState:
    """Apply every robot's body-frame step at once (rows of zeros for robots held still)."""
    return moved(world, state, state.positions + to_world(world.frames, steps))


def moved(world: Setup, state: WorldState, positions: np.ndarray) -> WorldState:
    """The state after `state`'s tick, its robots at `positions` (the leader's next heading)."""
    if world.course is None:
        return WorldState(state.tick + 1, positions, None)
    heading, target = next_heading(world.course, state.tick + 1, positions[world.leader], state.heading, state.target)
    return WorldState(state.tick + 1, positions, heading, target)
