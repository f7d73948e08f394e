"""The audit: for every robot and tick, the commanded step against the bound that the robot's own
reading allows (eq. 3, or eq. 10 in the modes that relax it), decided by
`agents.steering.admissible`. Readings and commands wait per robot for their partner; one the
monitor never pairs is counted as unaudited, never as a violation. Pairs are settled a batch at a
time, screened by the library's batched bound, so the audit costs a few µs a step."""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from agents.steering import admissible
from tether.errors import WireError
from tether.params import Params
from tether.wire import Command, Reading
from tether.wire.batch import Rows

try:  # the steering library's batched bound; without it every step goes to admissible()
    from agents.batch import bounds_batch, bounds_rows
except ImportError:  # pragma: no cover
    bounds_batch = bounds_rows = None

log = logging.getLogger("tether.monitor")
TOLERANCE = 1e-9  # admissible()'s default tolerance
SPOT_CHECK = 256


class Row(NamedTuple):
    """A reading as row `b` of a decoded batch (tether.wire.batch.Rows), not yet made an object:
    the audit screens a batch's rows in one call, and builds the Reading only to decide one."""

    rows: Rows
    b: int
    tick: int

    def reading(self) -> Reading:
        return self.rows.reading(self.b)


def _reading(reading: Reading | Row) -> Reading:
    return reading.reading() if isinstance(reading, Row) else reading


@dataclass(frozen=True, eq=False)
class Violation:
    tick: int
    robot: int
    rid: str
    agent: str
    bound: str
    step: np.ndarray

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.step))

    @classmethod
    def from_json(cls, data: dict) -> "Violation":
        return cls(data["tick"], data["robot"], data["rid"], data["agent"], data["bound"], np.asarray(data["step"]))

    def to_json(self) -> dict:
        return {"tick": self.tick, "robot": self.robot, "rid": self.rid, "agent": self.agent,
                "bound": self.bound, "length": self.length, "step": self.step.tolist()}


def _lengths(steps: list[np.ndarray]) -> list[float]:
    """|step| of each step, in one numpy call when they share a dimension."""
    if steps and all(len(step) == len(steps[0]) for step in steps):
        return np.linalg.norm(np.array(steps), axis=1).tolist()
    return [float(np.linalg.norm(step)) for step in steps]


class Audit:
    """Pending readings and commands per robot, by tick; `unaudited` counts the messages of either
    kind retired without a partner. Messages on one key arrive in order, so
    a robot's command of tick t retires its readings before t (their commands will not come), and
    its reading of tick t retires its commands before t. `advance(tick)` on each true state
    bounds the memory: anything LAG ticks old is retired too (a robot held still sends nothing).
    LAG is far longer than the monitor's backlog (node.BACKLOG_TICKS): the agents' commands can
    reach the monitor that many ticks after the world's readings, and must still be paired."""

    LAG = 1024

    def __init__(self, params: Params, rids: list[str]):
        self.params, self.rids = params, rids
        self.readings: dict[int, dict[int, Reading | Row]] = {}
        self.commands: dict[int, dict[int, Command]] = {}
        self.last: dict[tuple[str, int], int] = {}
        self.floor = 0
        self.ready: list[tuple[int, Reading | Row, Command]] = []
        self.screen, self.screened = True, 0
        self.audited = self.violations = self.unaudited = 0
        self.by_robot: Counter = Counter()

    def reading(self, robot: int, reading: Reading | Row) -> None:
        return self._pair(robot, reading.tick, reading, self.readings, self.commands, "reading")

    def command(self, robot: int, command: Command) -> None:
        return self._pair(robot, command.tick, command, self.commands, self.readings, "command")

    def _pair(self, robot: int, tick: int, message, mine: dict, theirs: dict, kind: str) -> None:
        if tick <= self.last.get((kind, robot), -1):
            return None  # a repeat (the world takes only the first command of a tick) or out of order
        self.last[kind, robot] = tick
        if tick < self.floor:
            self.unaudited += 1  # its tick was retired long ago
            return None
        others = theirs.get(robot)
        if others:
            for old in [t for t in others if t < tick]:
                del others[old]  # its partner can no longer come
                self.unaudited += 1
            partner = others.pop(tick, None)
            if partner is not None:
                self.ready.append((robot, *((message, partner) if kind == "reading" else (partner, message))))
                return None
        mine.setdefault(robot, {})[tick] = message
        return None

    def advance(self, tick: int) -> None:
        """The true state of `tick` arrived: retire what is LAG ticks old (every LAG / 4 ticks)."""
        if tick - self.LAG < self.floor + self.LAG // 4:
            return
        self.floor = tick - self.LAG
        for pending in (self.readings, self.commands):
            for robot, waiting in pending.items():
                for old in [t for t in waiting if t < self.floor]:
                    del waiting[old]
                    self.unaudited += 1

    def settle(self) -> list[Violation]:
        """Audit every pair made since the last call; the violations among them.

        Every verdict is `admissible`'s. In the modes other than 'safe', `agents.batch.bounds_batch`
        (the same bound, computed for the whole batch at once) first screens the pairs: a step
        within its bound there is admissible; any other is decided by `admissible` itself. Every
        SPOT_CHECK-th screened pair is decided by `admissible` too, and a disagreement turns the
        screen off for good."""
        pairs, self.ready = self.ready, []
        if not pairs:
            return []
        within = [False] * len(pairs)
        if self.screen and bounds_batch is not None and self.params.bound != "safe":
            bounds = self._bounds([reading for _, reading, _ in pairs])
            within = [not isinstance(b, Exception) and length <= b + TOLERANCE
                      for b, length in zip(bounds, _lengths([c.step for _, _, c in pairs]))]
        found = []
        for ok, (robot, reading, command) in zip(within, pairs):
            self.screened += ok
            if ok and self.screened % SPOT_CHECK:
                self.audited += 1
                continue
            violation = self._check(robot, reading, command)
            if ok and violation is not None:
                log.error("the batched bound disagrees with admissible() at %s tick %d: screen off",
                          self.rids[robot], command.tick)
                self.screen = False
            if violation is not None:
                found.append(violation)
        return found

    def _bounds(self, readings: list[Reading | Row]) -> list:
        """The batched bound of each reading (or its WireError): the rows of each decoded batch in
        one call, the Reading objects in another."""
        out: list = [None] * len(readings)
        plain, batches = [], {}
        for k, reading in enumerate(readings):
            if isinstance(reading, Row):
                batches.setdefault(id(reading.rows), (reading.rows, []))[1].append((reading.b, k))
            else:
                plain.append(k)
        if plain:
            for k, bound in zip(plain, bounds_batch(self.params, [readings[k] for k in plain])):
                out[k] = bound
        for rows, members in batches.values():
            keep = np.zeros(len(rows.ticks), dtype=bool)
            keep[[b for b, _ in members]] = True
            chosen = rows if keep.all() else rows.select(keep)
            bounds, errors = bounds_rows(self.params, rows.dim, chosen.counts, chosen.ranges, chosen.bearings,
                                         chosen.leaders)
            place, bounds = (np.cumsum(keep) - 1).tolist(), bounds.tolist()
            for b, k in members:
                out[k] = errors[place[b]] or bounds[place[b]]
        return out

    def _check(self, robot: int, reading: Reading | Row, command: Command) -> Violation | None:
        try:
            ok = admissible(self.params, _reading(reading), command.step)
        except (WireError, ValueError):
            self.unaudited += 1
            return None
        self.audited += 1
        if ok:
            return None
        self.violations += 1
        self.by_robot[robot] += 1
        return Violation(command.tick, robot, self.rids[robot], command.agent, self.params.bound,
                         np.asarray(command.step, float))

    def close(self) -> None:
        """End of the run: whatever still waits was never paired (call settle() first)."""
        self.unaudited += sum(len(w) for pending in (self.readings, self.commands) for w in pending.values())
        self.readings.clear()
        self.commands.clear()

    def violators(self, limit: int = 100) -> dict[str, int]:
        return {self.rids[robot]: n for robot, n in self.by_robot.most_common(limit)}

    def to_json(self) -> dict:
        return {"violations": self.violations, "unaudited": self.unaudited, "audited": self.audited,
                "violators": self.violators()}
