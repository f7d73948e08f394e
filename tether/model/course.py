"""The leader's course in the world frame (paper §VI): sharp turns at scheduled ticks and mirror
reflection off the arena's walls. Pure functions; the world rotates the heading into the leader's
body frame elsewhere."""

from __future__ import annotations

from bisect import bisect_left
from dataclasses import dataclass, field

import numpy as np


def _unit(vector, name: str) -> np.ndarray:
    v = np.array(vector, dtype=float)
    norm = float(np.linalg.norm(v))
    if v.ndim != 1 or not np.isfinite(norm) or norm == 0:
        raise ValueError(f"{name} must be a nonzero finite vector, got {vector!r}")
    v = v if abs(norm - 1) <= 1e-9 else v / norm
    v.flags.writeable = False
    return v


@dataclass(frozen=True, eq=False)
class Course:
    """Initial unit heading, ((tick, unit heading), ...) turns, (dim, 2) arena or None, and the
    leader's step length (used to reflect before a step would cross a wall)."""

    heading: np.ndarray
    turns: tuple = ()
    arena: np.ndarray | None = None
    speed: float = 0.0
    ticks: tuple = field(init=False, repr=False)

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
        put("heading", heading)
        put("turns", turns)
        put("ticks", ticks)
        put("speed", float(self.speed))

    @classmethod
    def from_scenario(cls, scenario) -> Course:
        return cls(scenario.heading, scenario.turns, scenario.arena, scenario.params.leader_speed)


def scheduled(course: Course, tick: int) -> np.ndarray | None:
    """The heading the schedule imposes at exactly `tick`, or None."""
    i = bisect_left(course.ticks, tick)
    return course.turns[i][1] if i < len(course.ticks) and course.ticks[i] == tick else None


def reflect(arena: np.ndarray, position, heading, step: float) -> np.ndarray:
    """Mirror the heading's component normal to each wall that the leader is beyond, or would
    cross with a step of length `step`, when that component points outward."""
    x = np.asarray(position, dtype=float)
    h = np.array(heading, dtype=float)
    ahead = x + step * h
    low, high = arena[:, 0], arena[:, 1]
    out = ((h < 0) & ((x < low) | (ahead < low))) | ((h > 0) & ((x > high) | (ahead > high)))
    h[out] = -h[out]
    return h


def next_heading(course: Course, tick: int, position, heading) -> np.ndarray:
    """The world-frame unit heading in force during `tick`: the turn scheduled for `tick` (if any)
    replaces `heading`, then walls reflect it. Returns a new array."""
    turn = scheduled(course, tick)
    h = np.array(heading if turn is None else turn, dtype=float)
    if course.arena is not None:
        h = reflect(course.arena, position, h, course.speed)
    return h


def path(course: Course, start, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """The leader's free course when every step is a full `speed` step (no neighbours holding it
    back): positions (ticks + 1, dim) and the heading of each tick (ticks, dim)."""
    x = np.array(start, dtype=float)
    h = course.heading
    positions, headings = [x.copy()], []
    for tick in range(ticks):
        h = next_heading(course, tick, x, h)
        x = x + course.speed * h
        headings.append(h)
        positions.append(x.copy())
    return np.array(positions), np.array(headings).reshape(ticks, len(x))
