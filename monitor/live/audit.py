"""The audit: for every robot and tick, the commanded step against the bound that the robot's own
reading allows (eq. 3, eq. 10 or the `safe` rule), decided by `tether.law.admissible`, a tick at
a time. Readings and first commands are gathered per tick. The world's next state says which
robots it held still, so which commands it took: a tick is settled as soon as those have all come
(commands reach the monitor on the agents' links, not the world's, so they may trail its state),
or LAG ticks later at the latest. A reading without a command, or a command without a reading,
is unaudited, never a violation: a robot held still sends nothing.

A law other than tether's own (`own=False`) is not audited against a bound of its own: each of its
steps is measured against eq. 3's bound (mode 'strict') and counted "over eq. 3" when longer, which
is no violation of that law."""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from tether import law
from tether.params import Params
from tether.readings import Readings
from tether.wire import CommandsIn, ReadingsIn

LAG = 256
"""Ticks after its own that a tick waits at most for a command the world took (then it is unaudited)."""


@dataclass(frozen=True, eq=False)
class Violation:
    """A commanded step over the bound its reading allows."""

    tick: int
    robot: int
    agent: str
    bound: str
    step: np.ndarray

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.step))


@dataclass(eq=False)
class _Open:
    """What has arrived of one tick."""

    robots: int
    dim: int
    parts: list[tuple[np.ndarray, Readings]] = field(default_factory=list)
    read: np.ndarray = field(init=False)
    answered: np.ndarray = field(init=False)
    taken: np.ndarray | None = None  # the robots whose commands the world took (from its next state)
    steps: np.ndarray = field(init=False)
    agents: np.ndarray = field(init=False)  # (object) each robot's first command's agent, "" for none

    def grow(self, robots: int) -> None:
        """Room for robots that joined (§VII)."""
        more = robots - self.robots
        if more > 0:
            self.read = np.concatenate([self.read, np.zeros(more, dtype=bool)])
            self.answered = np.concatenate([self.answered, np.zeros(more, dtype=bool)])
            self.steps = np.vstack([self.steps, np.zeros((more, self.dim))])
            self.agents = np.concatenate([self.agents, _nobody(more)])
            if self.taken is not None:
                self.taken = np.concatenate([self.taken, np.zeros(more, dtype=bool)])
            self.robots = robots

    def __post_init__(self) -> None:
        self.read = np.zeros(self.robots, dtype=bool)
        self.answered = np.zeros(self.robots, dtype=bool)
        self.steps = np.zeros((self.robots, self.dim))
        self.agents = _nobody(self.robots)


def _nobody(robots: int) -> np.ndarray:
    out = np.empty(robots, dtype=object)
    out[:] = ""
    return out


@dataclass(frozen=True, eq=False)
class Settled:
    """One tick, audited: the readings of the robots in `robots` (in robot order), every robot's
    first command (`answered`, `steps` (N, dim), `agents`), the violations and the unaudited count."""

    tick: int
    robots: np.ndarray
    readings: Readings
    answered: np.ndarray
    steps: np.ndarray
    agents: list[str]
    violations: list[Violation]
    unaudited: int
    over_eq3: int = 0


class Audit:
    def __init__(self, params: Params, robots: int, dim: int, own: bool = True):
        """`own`: the run's law is one of tether's own (audited against its mode's bound);
        otherwise its steps are measured against eq. 3 (`over_eq3`)."""
        self.params, self.robots, self.dim, self.own = params, robots, dim, own
        self.eq3 = dataclasses.replace(params, bound="strict")
        self.over_eq3 = 0
        self.open: dict[int, _Open] = {}
        self.settled: set[int] = set()  # settled ticks at or above floor
        self.floor = 0  # ticks below it are settled
        self.latest = -1  # the latest state's tick
        self.audited = self.violations = self.unaudited = 0
        self.by_robot: Counter = Counter()
        self.present: tuple[np.ndarray | None, int] = (None, robots)  # the latest state's group, its robots

    def grow(self, robots: int) -> None:
        """Robots joined the run (§VII): every open tick makes room for them."""
        if robots > self.robots:
            self.robots = robots
            for book in self.open.values():
                book.grow(robots)

    def _book(self, tick: int, count: int) -> _Open | None:
        """The open book of `tick` for `count` messages; None (all of them unaudited) once it is settled."""
        if tick < self.floor or tick in self.settled:
            self.unaudited += count  # they came after their tick was settled
            return None
        found = self.open.get(tick)
        if found is None:
            found = self.open[tick] = _Open(self.robots, self.dim)
        return found

    def _fresh(self, robots: np.ndarray, ticks: list[int], seen: str):
        """(book, rows, robots) per tick of a batch: the rows whose robot is not yet `seen` in its
        book, the first of each robot within the batch (a repeat is ignored)."""
        ticks_ = np.asarray(ticks, dtype=np.int64)
        groups = (
            [(int(ticks_[0]), np.arange(len(ticks_)))]
            if len(ticks_) and (ticks_ == ticks_[0]).all()
            else [(int(t), np.flatnonzero(ticks_ == t)) for t in np.unique(ticks_)]
        )
        for tick, rows in groups:
            book = self._book(tick, len(rows))
            if book is None:
                continue
            mine = robots[rows]
            new = ~getattr(book, seen)[mine]
            if not new.all():
                rows, mine = rows[new], mine[new]
            if len(mine) > 1 and not (mine[1:] > mine[:-1]).all() and len(np.unique(mine)) < len(mine):
                # repeats within the batch (robots in increasing order have none): the first of each
                _, first = np.unique(mine, return_index=True)
                first.sort()
                rows, mine = rows[first], mine[first]
            if len(rows):
                yield book, rows, mine

    def take_readings(self, robots: list[int], decoded: ReadingsIn) -> None:
        """Readings decoded in one batch; `robots[b]` is the robot of decoded reading b."""
        for book, rows, mine in self._fresh(np.asarray(robots, dtype=np.int64), decoded.ticks, "read"):
            book.read[mine] = True
            keep = np.zeros(len(decoded.ticks), dtype=bool)
            keep[rows] = True
            book.parts.append((mine, decoded.readings if keep.all() else decoded.readings.select(keep)))

    def take_commands(self, robots: list[int], decoded: CommandsIn) -> None:
        """Commands decoded in one batch; `robots[b]` is the robot of decoded command b. The first
        command of a robot and tick counts (as the world takes it); repeats are ignored."""
        for book, rows, mine in self._fresh(np.asarray(robots, dtype=np.int64), decoded.ticks, "answered"):
            book.answered[mine] = True
            book.steps[mine] = decoded.steps[rows]
            agents = decoded.agents
            first = agents[rows[0]]
            if agents.count(first) == len(agents):  # (a batch is one agent's)
                book.agents[mine] = first
            else:
                book.agents[mine] = np.array(agents, dtype=object)[rows]

    def advance(self, tick: int, held: np.ndarray, present: np.ndarray | None = None) -> list[Settled]:
        """The world's state of `tick` arrived, with the robots it `held` still in the step of tick
        − 1: that tick is settled once every other robot's command is in; any tick LAG before is
        settled now. `present`: the robots in the group (None: all); one that left sent nothing."""
        self.latest = max(self.latest, tick)
        book = self.open.get(tick - 1)
        group, self.present = self.present, (present, self.robots if present is None else len(present))
        if book is not None:
            book.taken = np.ones(self.robots, dtype=bool)
            book.taken[np.asarray(held, dtype=np.int64)] = False
            before, count = group  # the group of tick - 1: who was stepped
            book.taken[count:] = False
            if before is not None:
                book.taken[:count] &= before
        return self.settle()

    def settle(self, every: bool = False) -> list[Settled]:
        """Settle every tick whose commands are all in, or that waited LAG ticks (all, if `every`)."""
        done = [
            t
            for t, book in self.open.items()
            if every or t <= self.latest - LAG or (book.taken is not None and not (book.taken & ~book.answered).any())
        ]
        if not done:
            return []
        out = [self._audit(tick, self.open.pop(tick)) for tick in sorted(done)]
        self.settled.update(done)
        self.floor = min(self.open, default=max(self.settled) + 1)
        self.settled = {t for t in self.settled if t >= self.floor}
        return out

    def close(self) -> list[Settled]:
        """The end of the run: settle every tick still open."""
        return self.settle(every=True)

    def _audit(self, tick: int, book: _Open) -> Settled:
        if len(book.parts) == 1:  # (the tick's readings in one batch, as they mostly come)
            robots, readings = book.parts[0]
        elif book.parts:
            robots = np.concatenate([r for r, _ in book.parts])
            readings = Readings.concat([p for _, p in book.parts], self.dim)
        else:
            robots, readings = np.zeros(0, dtype=np.int64), Readings.concat([], self.dim)
        if len(robots) > 1 and not (robots[1:] >= robots[:-1]).all():
            order = np.argsort(robots, kind="stable")
            robots, readings = robots[order], readings.take(order)
        paired = book.answered[robots]
        both = robots[paired]
        count = int(paired.sum())
        unaudited = len(robots) - count + int(book.answered.sum()) - count
        mine = readings if count == len(robots) else readings.select(paired)  # the readings with a command
        violations, over = [], 0
        if len(both) and not self.own:
            over = int((~law.admissible(self.eq3, mine, book.steps[both])).sum())
            self.over_eq3 += over
        elif len(both):
            ok = law.admissible(self.params, mine, book.steps[both])
            for robot in both[~ok].tolist():
                violations.append(
                    Violation(tick, robot, book.agents[robot], self.params.bound, book.steps[robot].copy())
                )
                self.by_robot[robot] += 1
        self.audited += len(both)
        self.violations += len(violations)
        self.unaudited += unaudited
        agents = book.agents.tolist()
        return Settled(tick, robots, readings, book.answered, book.steps, agents, violations, unaudited, over)

    def to_json(self) -> dict:
        counts = {"audited": self.audited, "violations": self.violations, "unaudited": self.unaudited}
        return counts if self.own else {**counts, "over_eq3": self.over_eq3}

    def violators(self, rids: list[str], limit: int = 100) -> dict[str, int]:
        return {rids[robot]: n for robot, n in self.by_robot.most_common(limit)}
