"""The audit: for every robot and tick, the commanded step against the bound that the robot's own
reading allows (eq. 3, or eq. 10 in the modes that relax it), recomputed by the monitor with
`agents.steering.admissible`. The latest reading (or command, if it came first) of each robot
waits for its partner; one the monitor never pairs is counted as unaudited, never as a violation.
Memory is one pending reading and command per robot; each audit costs what one robot's bound does."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from agents.steering import admissible
from tether.errors import WireError
from tether.params import Params
from tether.wire import Command, Reading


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


class Audit:
    """Pending readings and commands by tick, then robot; `advance(tick)` on each true state
    retires the ticks that can no longer be paired (older than tick - LAG)."""

    LAG = 2

    def __init__(self, params: Params, rids: list[str]):
        self.params, self.rids = params, rids
        self.readings: dict[int, dict[int, Reading]] = {}
        self.commands: dict[int, dict[int, Command]] = {}
        self.done: dict[int, set[int]] = {}
        self.floor = 0
        self.audited = self.violations = self.unaudited = 0
        self.by_robot: Counter = Counter()

    def reading(self, robot: int, reading: Reading) -> Violation | None:
        tick = reading.tick
        if tick < self.floor or robot in self.done.get(tick, ()):
            self.unaudited += tick < self.floor
            return None
        command = self.commands.get(tick, {}).pop(robot, None)
        if command is not None:
            return self._check(robot, reading, command)
        self.readings.setdefault(tick, {})[robot] = reading  # the latest reading of this robot and tick
        return None

    def command(self, robot: int, command: Command) -> Violation | None:
        tick = command.tick
        if tick < self.floor:
            self.unaudited += 1
            return None
        if robot in self.done.get(tick, ()) or robot in self.commands.get(tick, {}):
            return None  # a second command for one tick: the world takes only the first
        reading = self.readings.get(tick, {}).pop(robot, None)
        if reading is not None:
            return self._check(robot, reading, command)
        self.commands.setdefault(tick, {})[robot] = command
        return None

    def advance(self, tick: int) -> None:
        """The true state of `tick` arrived: ticks before tick - LAG are closed."""
        self.floor = max(self.floor, tick - self.LAG + 1)
        for pending in (self.readings, self.commands):
            for old in [t for t in pending if t < self.floor]:
                self.unaudited += len(pending.pop(old))
        for old in [t for t in self.done if t < self.floor]:
            del self.done[old]

    def _check(self, robot: int, reading: Reading, command: Command) -> Violation | None:
        self.done.setdefault(reading.tick, set()).add(robot)
        try:
            ok = admissible(self.params, reading, command.step)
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
        """End of the run: whatever still waits was never paired."""
        self.advance(1 << 62)

    def violators(self, limit: int = 100) -> dict[str, int]:
        return {self.rids[robot]: n for robot, n in self.by_robot.most_common(limit)}

    def to_json(self) -> dict:
        return {"violations": self.violations, "unaudited": self.unaudited, "audited": self.audited,
                "violators": self.violators()}
