"""Which robots an agent steers, decided from what every agent can see: the claim tokens of the
run (`robot/<group>/<rid>/claim/<agent>`) and the adopters' tokens (`agent/<id>/adopt`). No agent
talks to another; each applies the same rules to the same tokens, so they agree once the tokens
have reached them all, and the world (which applies the first rule too) agrees with them:

- a robot held by several agents is owned by the smallest agent id; the others release it;
- an agent claims the robots it wants (`--robots`, or all) that no one holds;
- an adopter (`--adopt`) claims only its share of them: the adopters, sorted by id, deal the
  robots no one holds out in index order, one each in turn.

A robot no one has held for `patience` seconds is an orphan (a robot whose agent left, or whose
host vanished: its tokens vanish with the session); at join, the settled view counts at once."""

from __future__ import annotations

from dataclasses import dataclass, field

from tether.wire import keys

PATIENCE = 0.5
"""Seconds a robot must stay unheld before it is claimed, after the join: a rival's claim that
is on its way gets there first."""


@dataclass
class Roster:
    """One agent's view of the run's claims and adopters, and its own robots."""

    run: str
    robots: int
    agent: str
    wanted: frozenset[int] | None = None  # robots it steers when free (None: every robot)
    adopt: bool = False
    patience: float = PATIENCE
    holders: dict[int, set[str]] = field(default_factory=dict)
    adopters: set[str] = field(default_factory=set)
    mine: set[int] = field(default_factory=set)
    unheld_since: dict[int, float] = field(default_factory=dict)
    newcomers: bool = False  # steer the robots that join (§VII) beside `wanted`
    naming: int = 0  # the run's first robots, whose count fixes the robot ids' width (0: `robots`)
    departed: set[int] = field(default_factory=set)  # robots that left the group: no one steers them

    def __post_init__(self) -> None:
        if self.adopt:
            self.adopters.add(self.agent)
        self.naming = self.naming or self.robots

    def grow(self, robots: int, now: float) -> None:
        """Robots joined: the run has `robots` now; each newcomer may be claimed at once, by an
        adopter only after `patience` (an agent that wants it gets there first)."""
        for robot in range(self.robots, robots):
            self.unheld_since[robot] = now if self.adopt else now - self.patience
        self.robots = max(self.robots, robots)

    def depart(self, robot: int) -> bool:
        """A robot left the group: it is no one's to claim; True if this agent steered it."""
        self.departed.add(robot)
        self.unheld_since.pop(robot, None)
        return robot in self.mine

    def seen(self, key: str, alive: bool, now: float) -> int | None:
        """Apply one liveliness sample (a claim or an adopter's token); the robot it concerns."""
        parsed = keys.parse(key)
        if parsed is None or parsed.run != self.run:
            return None
        if parsed.kind == keys.ADOPTER:
            if parsed.name != self.agent:
                (self.adopters.add if alive else self.adopters.discard)(parsed.name)
            return None
        robot = parsed.robot
        if parsed.kind != keys.CLAIM or robot is None:
            return None
        if parsed.rid != keys.rid(robot, self.naming):
            return None
        holders = self.holders.setdefault(robot, set())
        (holders.add if alive else holders.discard)(parsed.name)
        if holders - {self.agent}:
            self.unheld_since.pop(robot, None)
        elif robot not in self.mine:
            self.unheld_since.setdefault(robot, now)
        return robot if robot < self.robots else None  # (kept: a newcomer's claim may come before its news)

    def owner(self, robot: int) -> str | None:
        holders = self.holders.get(robot, set()) | ({self.agent} if robot in self.mine else set())
        return min(holders) if holders else None

    def _free(self, now: float, settled: bool) -> list[int]:
        """The robots no one holds (nor this agent), unheld for `patience` s unless `settled`."""
        out = []
        for robot in range(self.robots):
            if robot in self.mine or self.holders.get(robot) or robot in self.departed:
                continue
            since = self.unheld_since.setdefault(robot, now)
            if settled or now - since >= self.patience:
                out.append(robot)
        return out

    def to_claim(self, now: float, settled: bool = False) -> list[int]:
        """The robots to claim now: the wanted ones no one holds, and an adopter's share of the
        others. `settled`: the view has just been gathered (at join), so no patience is needed."""
        free = [
            r
            for r in self._free(now, settled)
            if self.wanted is None or r in self.wanted or (self.newcomers and r >= self.naming)
        ]
        if not self.adopt:
            return free
        dealers = sorted(self.adopters)
        rank = dealers.index(self.agent)
        return [r for k, r in enumerate(free) if k % len(dealers) == rank]

    def to_release(self) -> list[int]:
        """This agent's robots that a smaller agent id holds too."""
        return sorted(r for r in self.mine if self.owner(r) != self.agent)

    def claimed(self, robots: list[int]) -> None:
        self.mine.update(robots)
        for robot in robots:
            self.unheld_since.pop(robot, None)

    def released(self, robots: list[int], now: float) -> None:
        for robot in robots:
            self.mine.discard(robot)
            if not self.holders.get(robot):
                self.unheld_since[robot] = now
