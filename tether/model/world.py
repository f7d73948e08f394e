"""The world as pure functions of explicit state (Gymnasium functional style): `initial`,
`observation`, `transition`. The world owns the true positions; robots only ever see readings."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from tether import rng as streams
from tether.model.course import Course, next_heading, toward
from tether.model.group import Decision, Group, present_links
from tether.model.group import regroup as regroup_group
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
    body_frames: str = "random"


@dataclass(frozen=True, eq=False)
class WorldState:
    """True state before the step of `tick`; `heading` is the leader's course in force this tick
    (zero once it has reached its target), `target` the location it heads for (None: a heading).
    `positions` has a row for every robot that ever was (a newcomer's index is the next unused
    one); a robot that left keeps its last position and is not `present`."""

    tick: int
    positions: np.ndarray
    heading: np.ndarray | None
    target: np.ndarray | None = None
    present: np.ndarray | None = None  # the robots in the group (None: all; §VII, tether.model.group)


def setup(scenario, seed: int | None = None, noise: str | None = None) -> Setup:
    """Fixed parts of a run; `noise` overrides the scenario's (see world.sensing.errors)."""
    seed = scenario.seed if seed is None else seed
    frames = body_frames(scenario.robots, scenario.dim, scenario.body_frames, streams.stream(seed, streams.FRAMES))
    course = Course.from_scenario(scenario) if scenario.leader is not None else None
    return Setup(scenario.params, frames, scenario.leader, course, seed, noise or scenario.noise, scenario.body_frames)


def newcomer_frames(seed: int, dim: int, kind: str, indices) -> np.ndarray:
    """Body frames of robots that joined: robot i's from its own stream (seed, FRAMES, i), so a
    newcomer's frame depends on the seed and its index alone."""
    return np.concatenate(
        [body_frames(1, dim, kind, streams.stream(seed, streams.FRAMES, int(i))) for i in indices]
    ).reshape(-1, dim, dim)


def fit(world: Setup, robots: int) -> Setup:
    """The setup with a body frame for each of `robots` robots (newcomers' from newcomer_frames)."""
    have, dim = world.frames.shape[0], world.frames.shape[1]
    if robots <= have:
        return world
    frames = np.concatenate([world.frames, newcomer_frames(world.seed, dim, world.body_frames, range(have, robots))])
    return replace(world, frames=frames)


def present(state: WorldState) -> np.ndarray:
    """The mask of the robots in the group."""
    return np.ones(len(state.positions), dtype=bool) if state.present is None else state.present


def regroup(
    world: Setup, state: WorldState, joins=(), leaves=(), split: bool | tuple = False, source: str = ""
) -> tuple[Setup, WorldState, list[Decision]]:
    """Apply the leaves, then the joins, requested for the start of `state.tick`, as
    `tether.model.group.regroup` judges them; the setup grows a frame for each newcomer."""
    if not len(joins) and not len(leaves):
        return world, state, []
    arena = None if world.course is None else world.course.arena
    params = world.params
    group, decisions = regroup_group(
        Group(state.positions, present(state), world.leader),
        state.tick,
        joins,
        leaves,
        params.d_max,
        params.d_m,
        arena,
        split,
        source,
    )
    mask = None if group.present.all() else group.present
    state = WorldState(state.tick, group.positions, state.heading, state.target, mask)
    return fit(world, len(group.positions)), state, decisions


def initial(
    scenario,
    world: Setup,
    tick: int = 0,
    positions: np.ndarray | None = None,
    heading: np.ndarray | None = None,
    target: np.ndarray | None = None,
    present: np.ndarray | None = None,
) -> WorldState:
    """State at `tick` (0, or a resumed tick with its logged positions, the previous heading and
    target, and who is present)."""
    positions = np.array(scenario.positions if positions is None else positions, dtype=float)
    mask = None if present is None or np.all(present) else np.asarray(present, dtype=bool)
    if world.course is None:
        return WorldState(tick, positions, None, None, mask)
    previous = world.course.heading if heading is None else np.asarray(heading, dtype=float)
    aim = world.course.target if tick == 0 and target is None else target
    heading, target = next_heading(world.course, tick, positions[world.leader], previous, aim)
    return WorldState(tick, positions, heading, target, mask)


def retarget(world: Setup, state: WorldState, target: np.ndarray) -> WorldState:
    """The state with a new target set at the start of its tick (a live target): the leader heads
    for it during this tick. `target` is checked already (`tether.model.course.check_target`)."""
    if world.course is None or world.leader is None:
        raise ValueError("a target needs a leader")
    heading = toward(world.course, state.positions[world.leader], target)  # as a target scheduled for this tick
    return WorldState(state.tick, state.positions, heading, target, state.present)


def observation(world: Setup, state: WorldState, pairs: np.ndarray | None = None) -> Observation:
    """Every robot's reading of this tick; the leader's alone carries its goal in body frame.
    `pairs`: the links of `state.positions` if known already (`tether.geometry.links`'s)."""
    robots, dim = state.positions.shape
    if state.present is not None and pairs is None:
        pairs = present_links(state.positions, state.present, world.params.d_max)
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
    """Apply every robot's body-frame step at once (rows of zeros for robots held still; a robot
    that left does not move)."""
    if state.present is not None:
        steps = np.where(state.present[:, None], steps, 0.0)
    return moved(world, state, state.positions + to_world(world.frames, steps))


def moved(world: Setup, state: WorldState, positions: np.ndarray) -> WorldState:
    """The state after `state`'s tick, its robots at `positions` (the leader's next heading)."""
    if world.course is None:
        return WorldState(state.tick + 1, positions, None, None, state.present)
    heading, target = next_heading(world.course, state.tick + 1, positions[world.leader], state.heading, state.target)
    return WorldState(state.tick + 1, positions, heading, target, state.present)
