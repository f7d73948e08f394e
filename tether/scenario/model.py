"""The Scenario: a validated, immutable description of one run's starting state and leader course."""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from tether import geometry, laws
from tether.errors import ScenarioError
from tether.model.course import REACH, check_target
from tether.params import BODY_FRAMES, NOISES, Params
from tether.scenario import checks

NAME = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")
DEFAULT_TICKS = 1000


def default_heading(dim: int) -> np.ndarray:
    """+x, the course of a leader whose heading is not given."""
    return np.eye(dim)[0]


@dataclass(frozen=True, eq=False)
class Scenario:
    """Initial true positions, parameters and the leader's world-frame course (paper §VI).

    Arrays are read-only. `turns` is ((tick, unit heading), ...) with strictly increasing ticks;
    `arena` is a (dim, 2) array of [min, max] per axis (walls reflect the leader) or None;
    `target` a location the leader heads for (None: its heading), reached within `reach`;
    `targets` ((tick, location), ...) targets set later (as a live viewer sets them, or a replay).
    How headings, turns and targets combine: tether.model.course. `law`: the steering law
    (`tether.law.laws.Chosen`; None: tether's own in mode params.bound; one of tether's own
    sets params.bound). `joins` ((tick, positions), ...) and `leaves` ((tick, robots, split), ...)
    are requests scheduled for the start of a tick (§VII), judged when they come due
    (tether.model.group), as live ones are."""

    name: str
    dim: int
    params: Params
    positions: np.ndarray
    leader: int | None = None
    heading: np.ndarray | None = None
    turns: tuple = ()
    arena: np.ndarray | None = None
    ticks: int = DEFAULT_TICKS
    seed: int = 0
    body_frames: str = "random"
    noise: str = "uniform"
    target: np.ndarray | None = None
    reach: float = REACH
    targets: tuple = ()
    law: Any = None
    joins: tuple = ()
    leaves: tuple = ()

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        name = checks.text(self.name, "name")
        if not NAME.match(name):
            raise ScenarioError("name", f"must be 1-64 characters of [A-Za-z0-9_-], got {name!r}")
        dim = checks.integer(self.dim, "dim")
        if dim not in (2, 3):
            raise ScenarioError("dim", f"must be 2 or 3, got {dim}")
        put("dim", dim)
        if not isinstance(self.params, Params):
            raise ScenarioError("params", f"must be a Params, got {checks.kind(self.params)}")
        if self.law is None:
            put("law", laws.own(self.params.bound))
        elif not isinstance(self.law, laws.Chosen):
            raise ScenarioError("law", f"must be a chosen law, got {checks.kind(self.law)}")
        elif self.law.builtin and self.law.name != self.params.bound:
            put("params", dataclasses.replace(self.params, bound=self.law.name))
        put("ticks", checks.integer(self.ticks, "ticks", low=1))
        put("seed", checks.integer(self.seed, "seed", low=0))
        put("body_frames", checks.choice(self.body_frames, "body_frames", BODY_FRAMES))
        put("noise", checks.choice(self.noise, "noise", NOISES))
        positions = checks.matrix(self.positions, "positions", dim)
        check_group(positions, self.params.d_max)
        put("positions", checks.frozen(positions))
        self._leader(len(positions), put)
        joins = tuple(join_of(j, f"join[{i}]", dim) for i, j in enumerate(checks.sequence(self.joins, "join")))
        put("joins", joins)
        leaves = tuple(leave_of(v, f"leave[{i}]") for i, v in enumerate(checks.sequence(self.leaves, "leave")))
        put("leaves", leaves)

    def _leader(self, robots: int, put) -> None:
        heading = default_heading(self.dim) if self.heading is None else self.heading
        put("heading", checks.frozen(checks.direction(heading, "leader.heading", self.dim)))
        turns = tuple(
            turn_of(t, f"leader.turns[{i}]", self.dim)
            for i, t in enumerate(checks.sequence(self.turns, "leader.turns"))
        )
        put("turns", increasing(turns, "leader.turns", "turn"))
        if self.leader is None:
            given = {
                "turns": bool(turns),
                "target": self.target is not None,
                "targets": bool(len(checks.sequence(self.targets, "leader.targets"))),
            }
            for name in (name for name, set_ in given.items() if set_):
                raise ScenarioError(f"leader.{name}", "needs a leader (leader.index)")
            if self.arena is not None:
                raise ScenarioError("leader.arena", "needs a leader (leader.index)")
            return
        index = checks.integer(self.leader, "leader.index")
        if not -robots <= index < robots:
            raise ScenarioError(
                "leader.index", f"must be in [{-robots}, {robots - 1}] for {robots} robots, got {index}"
            )
        put("leader", index % robots)
        if self.arena is not None:
            put("arena", checks.frozen(arena_of(self.arena, self.dim, self.positions[index % robots])))
        put("reach", checks.positive(self.reach, "leader.reach"))
        if self.target is not None:
            put("target", target_of(self.target, "leader.target", self.dim, self.arena))
        targets = tuple(
            timed_target(t, f"leader.targets[{i}]", self.dim, self.arena)
            for i, t in enumerate(checks.sequence(self.targets, "leader.targets"))
        )
        put("targets", increasing(targets, "leader.targets", "target"))

    @property
    def robots(self) -> int:
        return len(self.positions)

    @property
    def initial_links(self) -> int:
        """Number of pairs within d_max at tick 0 (the paper's 167 for its 32 robots)."""
        return len(geometry.links(self.positions, self.params.d_max))

    def to_dict(self) -> dict:
        """Plain lists, floats and ints (JSON/msgpack-friendly); `from_dict` rebuilds this scenario."""
        return {
            "name": self.name,
            "dim": self.dim,
            "ticks": self.ticks,
            "seed": self.seed,
            "body_frames": self.body_frames,
            "noise": self.noise,
            "params": self.params.to_dict(),
            "positions": self.positions.tolist(),
            "leader": {
                "index": self.leader,
                "heading": np.asarray(self.heading).tolist(),
                "turns": [[tick, h.tolist()] for tick, h in self.turns],
                "arena": None if self.arena is None else self.arena.tolist(),
                "target": None if self.target is None else self.target.tolist(),
                "reach": self.reach,
                "targets": [[tick, p.tolist()] for tick, p in self.targets],
            },
            **({} if self.law.builtin else {"law": {"name": self.law.name, "params": dict(self.law.params)}}),
            "join": [{"tick": tick, "positions": p.tolist()} for tick, p in self.joins],
            "leave": [{"tick": tick, "robots": list(r), "split": split} for tick, r, split in self.leaves],
        }

    def requests(self, tick: int) -> tuple[list, list, tuple]:
        """The joins' positions, the leaving robots and their `split` flags scheduled for `tick`."""
        joins = [p for t, rows in self.joins if t == tick for p in rows]
        leaves = [(r, split) for t, robots, split in self.leaves if t == tick for r in robots]
        return joins, [r for r, _ in leaves], tuple(split for _, split in leaves)

    @property
    def request_ticks(self) -> frozenset:
        """The ticks with a join or leave scheduled."""
        return frozenset(t for t, _ in self.joins) | frozenset(t for t, _, _ in self.leaves)


def increasing(timed: tuple, field: str, what: str) -> tuple:
    """`timed` ((tick, ...) entries), checked to come in strictly increasing ticks."""
    for i in range(1, len(timed)):
        if timed[i][0] <= timed[i - 1][0]:
            raise ScenarioError(
                f"{field}[{i}]", f"tick {timed[i][0]} must be greater than the previous {what}'s tick {timed[i - 1][0]}"
            )
    return timed


def turn_of(value, field: str, dim: int) -> tuple[int, np.ndarray]:
    item = checks.sequence(value, field)
    if len(item) != 2:
        raise ScenarioError(field, f"must be [tick, heading], got {len(item)} items")
    tick = checks.integer(item[0], f"{field}.tick", low=0)
    return tick, checks.frozen(checks.direction(item[1], f"{field}.heading", dim))


def join_of(value, field: str, dim: int) -> tuple[int, np.ndarray]:
    """A [[join]] table: `tick` and `positions` (one row per newcomer, world frame)."""
    table = checks.table(_table(value, field), field, JOIN)
    for key in JOIN:
        if key not in table:
            raise ScenarioError(f"{field}.{key}", "missing")
    tick = checks.integer(table["tick"], f"{field}.tick", low=0)
    return tick, checks.frozen(checks.matrix(table["positions"], f"{field}.positions", dim))


def leave_of(value, field: str) -> tuple[int, tuple[int, ...], bool]:
    """A [[leave]] table: `tick`, `robots` (indices) and `split` (leave even a cut vertex)."""
    table = checks.table(_table(value, field), field, LEAVE)
    for key in ("tick", "robots"):
        if key not in table:
            raise ScenarioError(f"{field}.{key}", "missing")
    tick = checks.integer(table["tick"], f"{field}.tick", low=0)
    robots = checks.sequence(table["robots"], f"{field}.robots")
    if not robots:
        raise ScenarioError(f"{field}.robots", "must not be empty")
    indices = tuple(checks.integer(r, f"{field}.robots[{k}]", low=0) for k, r in enumerate(robots))
    split = table.get("split", False)
    if not isinstance(split, bool):
        raise ScenarioError(f"{field}.split", f"must be true or false, got {checks.kind(split)} {split!r}")
    return tick, indices, split


JOIN = ("tick", "positions")
LEAVE = ("tick", "robots", "split")


def _table(value, field: str) -> dict:
    """A join or leave given as a table, or as the (tick, ...) tuple a Scenario holds."""
    if isinstance(value, tuple) and len(value) == 2:
        return {"tick": value[0], "positions": value[1]}
    if isinstance(value, tuple) and len(value) == 3:
        return {"tick": value[0], "robots": value[1], "split": value[2]}
    return value


def target_of(value, field: str, dim: int, arena: np.ndarray | None) -> np.ndarray:
    try:
        return checks.frozen(check_target(value, dim, arena))
    except ValueError as exc:
        raise ScenarioError(field, str(exc)) from None


def timed_target(value, field: str, dim: int, arena: np.ndarray | None) -> tuple[int, np.ndarray]:
    item = checks.sequence(value, field)
    if len(item) != 2:
        raise ScenarioError(field, f"must be [tick, target], got {len(item)} items")
    return checks.integer(item[0], f"{field}.tick", low=0), target_of(item[1], f"{field}.target", dim, arena)


def arena_of(value, dim: int, leader_position: np.ndarray) -> np.ndarray:
    rows = checks.sequence(value, "leader.arena")
    if len(rows) != dim:
        raise ScenarioError("leader.arena", f"needs one [min, max] per axis ({dim}), got {len(rows)}")
    arena = np.stack([checks.vector(row, f"leader.arena[{k}]", 2) for k, row in enumerate(rows)])
    for k, (low, high) in enumerate(arena):
        if not low < high:
            raise ScenarioError(f"leader.arena[{k}]", f"min must be < max, got [{low:g}, {high:g}]")
    outside = (leader_position < arena[:, 0]) | (leader_position > arena[:, 1])
    if outside.any():
        raise ScenarioError(
            "leader.arena",
            f"must contain the leader's initial position "
            f"{np.round(leader_position, 6).tolist()} (outside on axis {int(np.argmax(outside))})",
        )
    return arena


def check_group(positions: np.ndarray, d_max: float) -> None:
    """Distinct robots forming one connected group at d_max (Theorem 1 starts from a connected group)."""
    robots = len(positions)
    same = _coincident(positions)
    if same is not None:
        i, j = same
        raise ScenarioError(f"positions[{j}]", f"coincides with positions[{i}] (robots must be distinct)")
    pairs = geometry.links(positions, d_max)
    if geometry.component_count(robots, pairs) > 1:
        count, labels = geometry.components(robots, pairs)
        sizes = np.bincount(labels)
        smallest = int(np.argmin(sizes))
        cut = np.flatnonzero(labels == smallest)[:5].tolist()
        raise ScenarioError(
            "positions",
            f"initial group is disconnected at d_max = {d_max:g}: {robots} robots "
            f"form {count} components (sizes {', '.join(map(str, sorted(sizes, reverse=True)[:8]))}"
            f"{', ...' if count > 8 else ''}); e.g. robots {cut} are cut off. Theorem 1 needs "
            f"a connected group at tick 0",
        )


def _coincident(positions: np.ndarray) -> tuple[int, int] | None:
    """The first two robots (i < j) at the same position, by a sort of the rows, or None."""
    if len(positions) < 2:
        return None
    order = np.lexsort(positions.T[::-1])
    rows = positions[order]
    same = np.flatnonzero((rows[1:] == rows[:-1]).all(axis=1))
    if not len(same):
        return None
    i, j = sorted((int(order[same[0]]), int(order[same[0] + 1])))
    return i, j
