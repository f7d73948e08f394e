"""Which robots an agent steers, decided from what every agent can see: the claim tokens of the
run (`robot/<group>/<rid>/claim/<agent>`, `.../claim/<agent>.adopt`, or `<first>-<last>` in place
of `<rid>` for a run of robots) and the adopters' tokens
(`agent/<id>/adopt`). No agent talks to another; each applies the rules of `tether.wire.claims` to
the same tokens, so they agree once the tokens have reached them all, and the world and the monitor
(which apply its owner rule too) agree with them:

- a robot held by several agents is owned by a given claimant before an adopter, then by the
  smallest agent id; the others stop answering for it and release it;
- an agent given robots (`--robots`, or all) claims those no other given claim holds, at once
  when only adopters hold them;
- an adopter (`--adopt`) claims its share of the pool, the robots no given claim holds: the
  adopters, sorted by id, take contiguous blocks of it (`claims.deal`), so their shares differ by
  one robot at most. When the adopters or the pool change, an adopter claims its new share and
  hands a robot over only once the adopter it is dealt to holds it, so no robot goes unsteered.

A robot no one has held for `patience` seconds is an orphan (a robot whose agent left, or whose
host vanished: its tokens vanish with the session); at join, the settled view counts at once."""

from __future__ import annotations

from dataclasses import dataclass, field

from tether.wire import claims, keys
from tether.wire.messages import MAX_ROBOTS

PATIENCE = 0.5
"""Seconds a robot must stay unheld before it is claimed, after the join: a rival's claim that
is on its way gets there first."""


@dataclass
class Roster:
    """One agent's view of the run's claims and adopters, and its own robots."""

    run: str
    robots: int
    agent: str
    wanted: frozenset[int] | None = None  # robots it steers (None: every robot)
    adopt: bool = False
    patience: float = PATIENCE
    others: claims.Holders = field(init=False)  # the other agents' live claims
    adopters: set[str] = field(default_factory=set)
    mine: set[int] = field(default_factory=set)
    unheld_since: dict[int, float] = field(default_factory=dict)
    newcomers: bool = False  # steer the robots that join (§VII) beside `wanted`
    naming: int = 0  # the run's first robots, whose count fixes the robot ids' width (0: `robots`)
    departed: set[int] = field(default_factory=set)  # robots that left the group: no one steers them

    def __post_init__(self) -> None:
        self.naming = self.naming or self.robots
        # claims of robots beyond `robots` are kept too: a newcomer's claim may come before its news
        self.others = claims.Holders(self.run, MAX_ROBOTS, naming=self.naming)
        if self.adopt:
            self.adopters.add(self.agent)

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
        if parsed.kind == keys.Kind.ADOPTER:
            if parsed.name != self.agent:
                (self.adopters.add if alive else self.adopters.discard)(parsed.name)
            return None
        claim = claims.parse(key, self.run, self.robots)
        if claim is None:
            return None
        if claim.agent != self.agent:  # (its own tokens, echoed, say nothing new)
            self.others.apply(claim, alive, key)
        for robot in claim.robots:
            if self.others.holding(robot):
                self.unheld_since.pop(robot, None)
            elif robot not in self.mine:
                self.unheld_since.setdefault(robot, now)
        return claim.robot if claim.robot < self.robots else None

    def holders(self, robot: int) -> dict[str, bool]:
        """The live claimants of `robot` (agent -> adopted), this agent among them if it holds it."""
        out = dict(self.others.holding(robot))
        if robot in self.mine:
            out[self.agent] = self.adopt
        return out

    def owner(self, robot: int) -> str | None:
        return claims.owner(self.holders(robot))

    def dealt(self) -> dict[int, str]:
        """robot -> the adopter it is dealt to, over the pool (the robots no given claim holds)."""
        pool = [r for r in range(self.robots) if not self.others.given(r) and r not in self.departed]
        return {r: a for a, share in claims.deal(pool, self.adopters).items() for r in share}

    def _ready(self, robot: int, now: float, settled: bool) -> bool:
        """Whether a robot not held here may be claimed now: at once if someone holds it (the rule
        settles the contest), else once it has been unheld for `patience` s (or the view is `settled`)."""
        if self.others.holding(robot):
            return True
        since = self.unheld_since.setdefault(robot, now)
        return settled or now - since >= self.patience

    def to_claim(self, now: float, settled: bool = False) -> list[int]:
        """The robots to claim now: the given ones no other given claim holds, or an adopter's
        share. `settled`: the view has just been gathered (at join), so no patience is needed."""
        dealt = self.dealt() if self.adopt else {}
        out = []
        for robot in range(self.robots):
            if robot in self.mine or robot in self.departed:
                continue
            if self.wanted is not None and robot not in self.wanted and not (self.newcomers and robot >= self.naming):
                continue
            if self.adopt and dealt.get(robot) != self.agent:
                continue
            if not self.adopt and self.others.given(robot):
                continue  # another given claim (the smaller id keeps a robot both claim at once)
            if self._ready(robot, now, settled):
                out.append(robot)
        return out

    def to_release(self) -> list[int]:
        """This agent's robots it gives up: those another owns by the rule; for an adopter also
        those dealt to another adopter that holds them already."""
        dealt = self.dealt() if self.adopt else {}
        return [robot for robot in sorted(self.mine) if self._yields(robot, dealt)]

    def _yields(self, robot: int, dealt: dict[int, str]) -> bool:
        if not self.adopt:
            return claims.owner(self.holders(robot)) != self.agent
        if self.others.given(robot):
            return True
        to = dealt.get(robot, self.agent)
        return to != self.agent and to in self.others.holding(robot)

    def claimed(self, robots: list[int]) -> None:
        self.mine.update(robots)
        for robot in robots:
            self.unheld_since.pop(robot, None)

    def released(self, robots: list[int], now: float) -> None:
        for robot in robots:
            self.mine.discard(robot)
            if not self.others.holding(robot):
                self.unheld_since[robot] = now
