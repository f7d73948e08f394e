"""Who steers which robot: the one home of the rules the world (`tether.world.referee`), the agents
(`tether.agents.membership`) and the monitor (`tether.monitor.live.handler`) apply to a run's claim
tokens, so that they agree without talking.

- A claim is a liveliness token `robot/<group>/<rid>/claim/<agent>` (a robot the agent was given:
  `--robots`, or every robot) or `.../claim/<agent>.adopt` (a robot it adopted); in place of
  `<rid>`, `<first>-<last>` claims every robot from first to last of one key group with one
  token (`runs`: an agent holds one token per run of its robots in a group, not one per robot).
  A robot is held by an agent while any live token of that agent covers it.
- A robot's owner, of its live claimants: a given claim before any adopted one, then the smallest
  agent id (`owner`). The world takes a robot's command from its owner alone.
- The adopters deal out the pool, the robots no given claim holds, in contiguous blocks in index
  order, by adopter id (`deal`): any two shares differ by one robot at most, whatever the ids.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from tether.wire import keys


@dataclass(frozen=True)
class Claim:
    """One claim token of a run: `agent` claims `robot` (to `last`, for a run of robots);
    `adopted` if it adopted it."""

    robot: int
    agent: str
    adopted: bool = False
    last: int | None = None

    @property
    def robots(self) -> range:
        return range(self.robot, (self.robot if self.last is None else self.last) + 1)


def parse(key: str, run: str, robots: int, naming: int | None = None) -> Claim | None:
    """The Claim a liveliness key names, or None for a key that is no claim on robots of this run
    (another run, an index out of range, not the robot's own id; `naming`: keys.robot_of)."""
    parsed = keys.parse(key)
    if parsed is None or parsed.kind != keys.Kind.CLAIM or parsed.run != run:
        return None
    robot = keys.robot_of(parsed, robots, naming)
    if robot is None:
        return None
    if not parsed.last:
        return Claim(robot, parsed.name, parsed.adopted)
    last = keys.robot_of(keys.Key(run, keys.Kind.CLAIM, parsed.last, keys.robot_index(parsed.last)), robots, naming)
    return None if last is None else Claim(robot, parsed.name, parsed.adopted, last)


def runs(robots: Iterable[int]) -> list[tuple[int, int]]:
    """The claim tokens of a set of robots: (first, last) of each run of consecutive robots within
    one key group (`keys.GROUP`), in order."""
    out: list[tuple[int, int]] = []
    for robot in sorted(set(robots)):
        if out and robot == out[-1][1] + 1 and robot // keys.GROUP == out[-1][0] // keys.GROUP:
            out[-1] = (out[-1][0], robot)
        else:
            out.append((robot, robot))
    return out


def owner(holders: Mapping[str, bool]) -> str | None:
    """The owner of a robot whose live claimants are `holders` (agent -> adopted): a given claim
    before an adopted one, then the smallest agent id; None when no one holds it."""
    return min(holders, key=lambda agent: (holders[agent], agent)) if holders else None


def deal(pool: Sequence[int], adopters: Iterable[str]) -> dict[str, list[int]]:
    """Each adopter's share of `pool` (sorted): adopter k of n, by id, takes the k-th of n
    contiguous blocks, so shares differ by one robot at most (and a key group's robots mostly
    go to one adopter)."""
    dealers, robots = sorted(set(adopters)), sorted(pool)
    n = len(dealers)
    return {a: robots[k * len(robots) // n : (k + 1) * len(robots) // n] for k, a in enumerate(dealers)}


@dataclass
class Holders:
    """The live claims of a run, per robot, and the owner of each (`owner`), kept with every change."""

    run: str
    robots: int  # grows as robots join (§VII)
    naming: int = 0  # the run's first robots, whose count fixes every robot id's width (0: `robots`)
    held: dict[int, dict[str, bool]] = field(default_factory=dict)  # robot -> {agent: adopted}
    owners: dict[int, str] = field(default_factory=dict)
    tokens: dict[int, dict[str, Claim]] = field(default_factory=dict)  # robot -> the live tokens covering it

    def update(self, key: str, alive: bool) -> Claim | None:
        """Apply one liveliness sample; the claim it concerns (None if it is no claim of this run)."""
        claim = parse(key, self.run, self.robots, self.naming or None)
        if claim is None:
            return None
        self.apply(claim, alive, key)
        return claim

    def apply(self, claim: Claim, alive: bool, key: str = "") -> None:
        """A token `key` naming `claim` came (`alive`) or went: each robot it covers is held by the
        agents whose live tokens cover it (given, if any of the agent's tokens is a given claim)."""
        key = key or f"{claim.agent}{keys.ADOPTED if claim.adopted else ''}"
        for robot in claim.robots:
            live = self.tokens.setdefault(robot, {})
            if alive:
                live[key] = claim
            else:
                live.pop(key, None)
            holders: dict[str, bool] = {}
            for c in live.values():
                holders[c.agent] = holders.get(c.agent, True) and c.adopted
            self.held[robot] = holders
            best = owner(holders)
            if best is None:
                self.owners.pop(robot, None)
            else:
                self.owners[robot] = best

    def owner(self, robot: int) -> str | None:
        return self.owners.get(robot)

    def holding(self, robot: int) -> Mapping[str, bool]:
        return self.held.get(robot, {})

    def given(self, robot: int) -> bool:
        """Whether an agent holds `robot` by a given claim (not adopted)."""
        return not all(self.held.get(robot, {}).values())
