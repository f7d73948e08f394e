"""The world's side of tick semantics: who may steer each robot, and which commands count.

Safety first (Theorem 1 needs every robot to move on readings of the same tick): only a command
answering the current tick, from the robot's claimant, is applied; any robot without one is held
still, which a zero step always allows (eq. 3)."""

from __future__ import annotations

import functools

import numpy as np

from tether.errors import WireError
from tether.wire import Rejection, claims, decode_batch, decode_commands, keys


class Claims:
    """Live liveliness claims per robot and each robot's owner, by the rule every process applies
    (`tether.wire.claims.owner`: a given claim before an adopted one, then the smallest agent id)."""

    def __init__(self, run: str, robots: int):
        self.run = run
        self.holders = claims.Holders(run, robots, naming=robots)  # `robots` grows as robots join (§VII)
        self.owners = self.holders.owners  # robot -> its owner, kept with every change

    @property
    def robots(self) -> int:
        return self.holders.robots

    @robots.setter
    def robots(self, robots: int) -> None:
        self.holders.robots = robots

    @property
    def naming(self) -> int:
        """The run's first robots, whose count fixes every robot id's width."""
        return self.holders.naming

    def update(self, key: str, alive: bool) -> int | None:
        """Apply one liveliness sample; returns the (first) robot it concerns (None if not a claim)."""
        robots = self.change(key, alive)
        return robots[0] if robots else None

    def change(self, key: str, alive: bool) -> range:
        """Apply one liveliness sample; the robots it concerns (none if not a claim)."""
        claim = self.holders.update(key, alive)
        return range(0) if claim is None else claim.robots

    def owner(self, robot: int) -> str | None:
        return self.owners.get(robot)

    def live(self) -> int:
        return len(self.owners)


BATCH = f"/{keys.Leaf.COMMANDS}"
_parse = functools.lru_cache(maxsize=1024)(keys.parse)  # (an agent's commands key, parsed once)


class Collector:
    """The commands of one tick: the step of every robot whose claimant answered it, zero for the rest."""

    def __init__(
        self,
        run: str,
        tick: int,
        dim: int,
        claims: Claims,
        routes: dict[str, int] | None = None,
        present: np.ndarray | None = None,
    ):
        """`routes`: command key -> robot index, for the run's own keys (others are parsed);
        `present`: the robots in the group (None: all): one that left is neither waited for nor
        steered."""
        self.run, self.tick, self.dim, self.claims, self.routes = run, tick, dim, claims, routes or {}
        self.present = present
        self.steps = np.zeros((claims.robots, dim))
        self.answered = np.zeros(claims.robots, dtype=bool)
        self.owners = dict(claims.owners)  # each robot's owner as the tick began
        self.expected = set(self.owners)
        if present is not None:
            self.expected -= set(np.flatnonzero(~present).tolist())
            self.answered[~present] = True  # never held: it is not in the group

    def judge(self, samples: list[tuple[str, bytes]]) -> list[WireError]:
        """Judge the commands that came, in order: an agent's `commands` message (its key ends
        in `/commands`) by `offer_batch`, each run of robots' own `command`s by `offer`."""
        out: list[WireError] = []
        run: list[tuple[str, bytes]] = []
        for key, payload in samples:
            if key.endswith(BATCH):
                if run:
                    out += self.offer(run)
                    run = []
                out += self.offer_batch(key, payload)
            else:
                run.append((key, payload))
        if run:
            out += self.offer(run)
        return out

    def offer(self, samples: list[tuple[str, bytes]]) -> list[WireError]:
        """Judge each (key, payload) in order and keep the accepted steps; the rejections, in order."""
        verdicts: list[WireError | None] = [None] * len(samples)
        routed = []
        for k, (key, _) in enumerate(samples):
            try:
                routed.append((k, self._robot(key)))
            except WireError as exc:
                verdicts[k] = exc
        decoded = decode_commands([samples[k][1] for k, _ in routed], self.dim)
        for j, error in decoded.errors.items():
            k = routed[j][0]
            verdicts[k] = WireError(error.reason, error.detail, samples[k][0])
        robots = [routed[j][1] for j in decoded.index]
        taken, rejected = self._judge(robots, decoded.ticks, decoded.agents)
        for b, (reason, detail) in rejected.items():
            k = routed[decoded.index[b]][0]
            verdicts[k] = WireError(reason, detail, samples[k][0])
        if taken:  # a robot's step is taken once a tick at most, so the order of these writes is moot
            self.steps[[robots[b] for b in taken]] = decoded.steps[taken]
        return [v for v in verdicts if v is not None]

    def offer_batch(self, key: str, payload: bytes) -> list[WireError]:
        """Judge an agent's `commands` message (one a tick, every robot it answers): each row as
        `offer` judges a robot's own command, by the same rules; the rejections, one per row
        rejected (or one for a message that is none, or whose agent is not its key's)."""
        parsed = _parse(key)
        if parsed is None or parsed.kind != keys.Kind.COMMANDS or parsed.run != self.run:
            return [WireError(Rejection.UNKNOWN_KEY, "not an agent's commands key", key)]
        try:
            batch = decode_batch(payload, self.dim)
        except WireError as exc:
            return [WireError(exc.reason, exc.detail, key)]
        if batch.agent != parsed.name:
            return [WireError(Rejection.SCHEMA, f"agent {batch.agent[:64]!r} on agent {parsed.name!r}'s key", key)]
        robots = batch.robots
        rejected: dict[int, tuple[str, str]] = {m: (e.reason, e.detail) for m, e in batch.errors.items()}
        outside = (robots < 0) | (robots >= self.claims.robots)
        if outside.any():
            for m in np.flatnonzero(outside).tolist():
                rejected.setdefault(m, (Rejection.UNKNOWN_ROBOT, "no robot of this run"))
        if rejected:
            rows = [m for m in range(len(robots)) if m not in rejected]
            taken, more = self._judge(robots[rows].tolist(), batch.tick, batch.agent)
            rejected.update({rows[b]: verdict for b, verdict in more.items()})
            taken = [rows[b] for b in taken]
        else:
            taken, rejected = self._judge(robots.tolist(), batch.tick, batch.agent)
        if len(taken) == len(robots):
            self.steps[robots] = batch.steps
        elif taken:
            self.steps[robots[taken]] = batch.steps[taken]
        return [
            WireError(reason, f"robot {int(robots[m])}: {detail}", key)
            for m, (reason, detail) in sorted(rejected.items())
        ]

    def _robot(self, key: str) -> int:
        robot = self.routes.get(key)
        if robot is None:
            parsed = keys.parse(key)
            if parsed is None or parsed.kind != keys.Kind.COMMAND or parsed.run != self.run:
                raise WireError(Rejection.UNKNOWN_KEY, "not a command key", key)
            robot = keys.robot_of(parsed, self.claims.robots, self.claims.naming)
            if robot is None:
                raise WireError(Rejection.UNKNOWN_ROBOT, f"no robot {parsed.rid[:32]!r} in this run", key)
        return robot

    def _judge(
        self, robots: list[int], ticks: list[int] | int, agents: list[str] | str
    ) -> tuple[list[int], dict[int, tuple[str, str]]]:
        """Judge commands in order, as if one at a time: row b steers robot `robots[b]` (of this
        run), answers tick `ticks[b]` and comes from `agents[b]` (a tick or agent alone: every
        row's). A row is taken if its robot is in the group, it answers the current tick, its
        agent owns the robot (the claims as they are now) and the robot has not answered this
        tick yet; its robot has then answered. The rows taken, and the (reason, detail) that
        rejects each other row, by row."""
        n, tick = len(robots), self.tick
        owner = self.claims.owner
        owners = [owner(robot) for robot in robots]
        if isinstance(agents, str):
            foreign = [o != agents for o in owners]
        else:
            foreign = [o != a for o, a in zip(owners, agents)]
        late = [t != tick for t in ticks] if not isinstance(ticks, int) else [ticks != tick] * n
        gone = [False] * n if self.present is None else (~self.present[robots]).tolist()
        answered = self.answered
        if not (any(foreign) or any(late) or any(gone) or answered[robots].any() or len(set(robots)) < n):
            answered[robots] = True  # (every row taken: the common case, judged at once)
            self.expected.difference_update(robots)
            return list(range(n)), {}
        taken: list[int] = []
        rejected: dict[int, tuple[str, str]] = {}
        for b, robot in enumerate(robots):
            if gone[b]:
                rejected[b] = (Rejection.UNKNOWN_ROBOT, f"robot {robot} has left the group")
            elif late[b]:
                rejected[b] = (
                    Rejection.WRONG_TICK,
                    f"answers tick {ticks if isinstance(ticks, int) else ticks[b]}, current is {tick}",
                )
            elif foreign[b]:
                agent = agents if isinstance(agents, str) else agents[b]
                rejected[b] = (Rejection.NOT_CLAIMANT, f"agent {agent!r} does not own it ({owners[b]!r} does)")
            elif answered[robot]:
                rejected[b] = (Rejection.WRONG_TICK, "second command for this tick")
            else:
                answered[robot] = True
                self.expected.discard(robot)
                taken.append(b)
        return taken, rejected

    def claimed(self, robot: int) -> None:
        """A robot's claims changed mid-tick: wait for its command only while the owner it had as
        the tick began owns it (a new owner is not waited for: it answers from the next tick on,
        if not this one; a tick with no deadline would otherwise wait for it for ever)."""
        if not self.answered[robot] and self.claims.owner(robot) != self.owners.get(robot):
            self.expected.discard(robot)

    @property
    def complete(self) -> bool:
        return not self.expected

    def held(self) -> np.ndarray:
        return np.flatnonzero(~self.answered)
