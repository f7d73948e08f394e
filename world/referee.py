"""The world's side of tick semantics: who may steer each robot, and which commands count.

Safety first (Theorem 1 needs every robot to move on readings of the same tick): only a command
answering the current tick, from the robot's claimant, is applied; any robot without one is held
still, which a zero step always allows (eq. 3)."""

from __future__ import annotations

import logging
import numpy as np

from tether.errors import WireError
from tether.wire import Command, Rejection, keys
from tether.wire.batch import decode_command_rows

log = logging.getLogger("tether.world")


class Claims:
    """Live liveliness claims per robot. When two agents claim one robot, the smaller agent id
    owns it; agents apply the same rule, so both sides agree without talking."""

    def __init__(self, run: str, robots: int):
        self.run, self.robots = run, robots
        self.claimants: dict[int, set[str]] = {}
        self.owners: dict[int, str] = {}  # robot -> its owner, kept with every change

    def update(self, key: str, alive: bool) -> int | None:
        """Apply one liveliness sample; returns the robot it concerns (None if not a claim)."""
        parsed = keys.parse(key)
        if parsed is None or parsed[1] != "claim":
            return None
        robot = keys.robot_index(parsed[2])
        if robot is None or robot >= self.robots:
            return None
        agent = key.rsplit("/", 1)[1]
        holders = self.claimants.setdefault(robot, set())
        (holders.add if alive else holders.discard)(agent)
        if holders:
            self.owners[robot] = min(holders)
        else:
            self.owners.pop(robot, None)
        return robot

    def owner(self, robot: int) -> str | None:
        return self.owners.get(robot)

    def live(self) -> int:
        return len(self.owners)


class Collector:
    """The commands of one tick."""

    def __init__(self, run: str, tick: int, dim: int, claims: Claims, routes: dict[str, int] | None = None):
        """`routes`: command key -> robot index, for the run's own keys (others are parsed)."""
        self.run, self.tick, self.claims, self.routes = run, tick, claims, routes or {}
        self.steps = np.zeros((claims.robots, dim))
        self.answered = np.zeros(claims.robots, dtype=bool)
        self.expected = set(claims.owners)

    def offer(self, key: str, payload: bytes) -> int:
        """Accept one command sample or raise WireError; returns the robot index."""
        robot = self._robot(key)
        try:
            command = Command.decode(payload)
        except WireError as exc:
            raise WireError(exc.reason, exc.detail, key) from None
        return self._accept(robot, key, command)

    def offer_many(self, samples: list[tuple[str, bytes]]) -> list[WireError]:
        """`offer` each (key, payload) in order, decoding them in one batch and storing the
        accepted steps at once; the rejections, in order."""
        verdicts: list = [None] * len(samples)
        routed = []
        for k, (key, _) in enumerate(samples):
            try:
                routed.append((k, self._robot(key)))
            except WireError as exc:
                verdicts[k] = exc
        dim = self.steps.shape[1]
        rows = decode_command_rows([samples[k][1] for k, _ in routed], dim)
        row_of = dict(zip(rows.index, range(len(rows.index))))
        robots, taken = [], []
        for j, (k, robot) in enumerate(routed):
            key, b = samples[k][0], row_of.get(j)
            try:
                if b is not None:
                    self._judge(robot, key, rows.ticks[b], dim, rows.agents[b])
                    robots.append(robot)
                    taken.append(b)
                    continue
                command = rows.others[j]
                if isinstance(command, WireError):
                    raise WireError(command.reason, command.detail, key)
                self._accept(robot, key, command)
            except WireError as exc:
                verdicts[k] = exc
        if taken:  # a robot's step is taken once a tick at most, so the order of these writes is moot
            self.steps[robots] = rows.steps[taken]
        return [v for v in verdicts if v is not None]

    def _robot(self, key: str) -> int:
        robot = self.routes.get(key)
        if robot is None:
            parsed = keys.parse(key)
            if parsed is None or parsed[1] != "command" or parsed[0] != self.run:
                raise WireError(Rejection.UNKNOWN_KEY, "not a command key", key)
            robot = keys.robot_index(parsed[2])
            if robot is None or robot >= self.claims.robots:
                raise WireError(Rejection.UNKNOWN_ROBOT, f"no robot {parsed[2]!r} in this run", key)
        return robot

    def _accept(self, robot: int, key: str, command: Command) -> int:
        self._judge(robot, key, command.tick, command.step.shape[0], command.agent)
        self.steps[robot] = command.step
        return robot

    def _judge(self, robot: int, key: str, tick: int, components: int, agent: str) -> None:
        """Raise the WireError that rejects a command of `tick` with a step of `components` from
        `agent`, or take it: the robot has answered this tick."""
        if tick != self.tick:
            raise WireError(Rejection.WRONG_TICK, f"answers tick {tick}, current is {self.tick}", key)
        if components != self.steps.shape[1]:
            raise WireError(Rejection.SCHEMA, f"step has {components} components", key)
        owner = self.claims.owner(robot)
        if agent != owner:
            raise WireError(Rejection.NOT_CLAIMANT, f"agent {agent!r} does not own it ({owner!r} does)", key)
        if self.answered[robot]:
            raise WireError(Rejection.WRONG_TICK, "second command for this tick", key)
        self.answered[robot] = True
        self.expected.discard(robot)

    def forget(self, robot: int) -> None:
        """A claimant left mid-tick: stop waiting for it."""
        if not self.answered[robot] and self.claims.owner(robot) is None:
            self.expected.discard(robot)

    @property
    def complete(self) -> bool:
        return not self.expected

    def held(self) -> np.ndarray:
        return np.flatnonzero(~self.answered)
