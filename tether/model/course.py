"""The leader's course in the world frame (paper §VI): a heading with sharp turns at scheduled
ticks and mirror reflection off the arena's walls, or a target location to head for (the paper's
"from a starting location to a target location"). Pure functions; the world rotates the heading
into the leader's body frame elsewhere.

The most recent instruction wins: a turn sets a heading and drops the target; a target (the
scenario's, a scheduled one, or one set live) replaces the heading until the next turn. At a tick
with both, the target wins. With a target the leader heads straight for it, and holds still once
it is within `reach` of it (a target is always inside the arena, so no wall is in the way)."""

from __future__ import annotations

import math
from bisect import bisect_left
from dataclasses import dataclass, field

import numpy as np

from tether.geometry import length

REACH = 2.0
"""Default distance (world units) within which the leader has reached its target."""


def _unit(vector, name: str) -> np.ndarray:
    v = np.array(vector, dtype=float)
    norm = float(np.linalg.norm(v))
    if v.ndim != 1 or not np.isfinite(norm) or norm == 0:
        raise ValueError(f"{name} must be a nonzero finite vector, got {vector!r}")
    v = v if abs(norm - 1) <= 1e-9 else v / norm
    v.flags.writeable = False
    return v


def check_target(target, dim: int, arena: np.ndarray | None) -> np.ndarray:
    """A target location: `dim` finite numbers, inside the arena if there is one; ValueError says
    what is wrong."""
    try:
        point = np.array(target, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"a target is {dim} numbers, got {target!r}") from None
    if point.shape != (dim,):
        raise ValueError(f"a target in a {dim}D run is {dim} numbers, got {np.shape(point)[0] if point.ndim else 0}")
    if not np.isfinite(point).all():
        raise ValueError(f"a target must be finite, got {point.tolist()}")
    if arena is not None and ((point < arena[:, 0]) | (point > arena[:, 1])).any():
        raise ValueError(f"target {point.tolist()} is outside the arena {np.asarray(arena).tolist()}")
    point.flags.writeable = False
    return point


@dataclass(frozen=True, eq=False)
class Course:
    """Initial unit heading, ((tick, unit heading), ...) turns, (dim, 2) arena or None, the leader's
    step length (to reflect before a step would cross a wall), and the initial target (or None),
    its reach, and ((tick, target), ...) targets scheduled for later ticks."""

    heading: np.ndarray
    turns: tuple = ()
    arena: np.ndarray | None = None
    speed: float = 0.0
    target: np.ndarray | None = None
    reach: float = REACH
    targets: tuple = ()
    ticks: tuple = field(init=False, repr=False)
    target_ticks: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        heading = _unit(self.heading, "heading")
        dim = len(heading)
        turns = tuple((int(t), _unit(h, f"turn at tick {t}")) for t, h in self.turns)
        ticks = tuple(t for t, _ in turns)
        if any(b <= a for a, b in zip(ticks, ticks[1:])) or any(t < 0 for t in ticks):
            raise ValueError(f"turn ticks must be >= 0 and strictly increasing, got {list(ticks)}")
        if any(len(h) != dim for _, h in turns):
            raise ValueError(f"every turn heading must have {dim} components")
        if self.arena is not None:
            arena = np.array(self.arena, dtype=float)
            if arena.shape != (dim, 2) or not (arena[:, 0] < arena[:, 1]).all():
                raise ValueError(f"arena must be {dim} rows of [min, max] with min < max")
            arena.flags.writeable = False
            put("arena", arena)
        if not self.speed >= 0:
            raise ValueError(f"speed must be >= 0, got {self.speed}")
        if not (math.isfinite(self.reach) and self.reach > 0):
            raise ValueError(f"reach must be > 0, got {self.reach}")
        if self.target is not None:
            put("target", check_target(self.target, dim, self.arena))
        targets = tuple((int(t), check_target(p, dim, self.arena)) for t, p in self.targets)
        target_ticks = tuple(t for t, _ in targets)
        if any(b <= a for a, b in zip(target_ticks, target_ticks[1:])) or any(t < 0 for t in target_ticks):
            raise ValueError(f"target ticks must be >= 0 and strictly increasing, got {list(target_ticks)}")
        put("heading", heading)
        put("turns", turns)
        put("ticks", ticks)
        put("targets", targets)
        put("target_ticks", target_ticks)
        put("speed", float(self.speed))
        put("reach", float(self.reach))

    @classmethod
    def from_scenario(cls, scenario) -> Course:
        return cls(
            scenario.heading,
            scenario.turns,
            scenario.arena,
            scenario.params.leader_speed,
            scenario.target,
            scenario.reach,
            scenario.targets,
        )


def _at(ticks: tuple, items: tuple, tick: int):
    i = bisect_left(ticks, tick)
    return items[i][1] if i < len(ticks) and ticks[i] == tick else None


def scheduled(course: Course, tick: int) -> np.ndarray | None:
    """The heading a turn imposes at exactly `tick`, or None."""
    return _at(course.ticks, course.turns, tick)


def scheduled_target(course: Course, tick: int) -> np.ndarray | None:
    """The target scheduled for exactly `tick`, or None."""
    return _at(course.target_ticks, course.targets, tick)


def reflect(arena: np.ndarray, position, heading, step: float) -> np.ndarray:
    """Mirror the heading's component normal to each wall that the leader is beyond, or would
    cross with a step of length `step`, when that component points outward. (In Python floats:
    the same float64 operations as numpy's on arrays, without their overhead.)"""
    x = np.asarray(position, dtype=float).tolist()
    h = np.array(heading, dtype=float).tolist()
    step = float(step)
    for k, (low, high) in enumerate(np.asarray(arena, dtype=float).tolist()):
        ahead = x[k] + step * h[k]
        if (h[k] < 0 and (x[k] < low or ahead < low)) or (h[k] > 0 and (x[k] > high or ahead > high)):
            h[k] = -h[k]
    return np.array(h)


def arrived(position, target: np.ndarray | None, reach: float) -> bool:
    """Whether a leader at `position` is within `reach` of `target` (never, without a target)."""
    return target is not None and length(np.asarray(position, dtype=float) - target) <= reach


def reached(course: Course, position, target: np.ndarray | None) -> bool:
    """Whether the leader at `position` is within the course's `reach` of `target`."""
    return arrived(position, target, course.reach)


def toward(course: Course, position, target: np.ndarray) -> np.ndarray:
    """The unit direction from `position` to `target`; zero once the target is reached."""
    if reached(course, position, target):
        return np.zeros(len(target))
    gap = target - np.asarray(position, dtype=float)
    return gap / length(gap)


def next_heading(
    course: Course, tick: int, position, heading, target: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """The world-frame heading in force during `tick` and the target then: a turn scheduled for
    `tick` replaces `heading` and drops the target, a target scheduled for `tick` replaces the
    target (the target wins a tie); with a target the leader heads for it (zero once reached),
    without one walls reflect the heading. Returns new arrays."""
    turn = scheduled(course, tick)
    if turn is not None:
        heading, target = turn, None
    later = scheduled_target(course, tick)
    if later is not None:
        target = later
    if target is not None:
        return toward(course, position, target), target
    h = np.array(heading, dtype=float)
    if course.arena is not None:
        h = reflect(course.arena, position, h, course.speed)
    return h, None


def path(course: Course, start, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """The leader's free course when every step is a full `speed` step (no neighbours holding it
    back): positions (ticks + 1, dim) and the heading of each tick (ticks, dim)."""
    x = np.array(start, dtype=float)
    h, target = course.heading, course.target
    positions, headings = [x.copy()], []
    for tick in range(ticks):
        h, target = next_heading(course, tick, x, h, target)
        x = x + course.speed * h
        headings.append(h)
        positions.append(x.copy())
    return np.array(positions), np.array(headings).reshape(ticks, len(x))
