"""The monitor's handler: takes the bus samples of one run and returns the log entries that
describe it: true state and connectivity, the scene, events, the audit's violations and, a tick
at a time, every robot's reading and command. It does no I/O of its own."""

from __future__ import annotations

import logging
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from tether import laws
from tether.connectivity import Tally, check, lambda2_every
from tether.errors import WireError
from tether.model.course import REACH, arrived
from tether.monitor.live.audit import LAG, Audit, Settled
from tether.monitor.live.events import Events
from tether.monitor.log import records as r
from tether.params import Params
from tether.profile import peak_rss_mb
from tether.travel import Travel
from tether.wire import (
    AgentStats,
    CommandsIn,
    GroupChange,
    ReadingsIn,
    Recorded,
    Rejection,
    Rejections,
    RunInfo,
    State,
    Status,
    TargetChange,
    claims,
    decode_batch,
    decode_commands,
    decode_readings,
    keys,
)
from tether.wire.keys import Kind
from tether.wire.robots import too_many, too_many_rows

log = logging.getLogger("tether.monitor")
MAX_JOIN = 100_000  # robots a state may add beyond those the monitor knows of (newcomers it was not told of)


@dataclass(frozen=True)
class Recording:
    """What the log keeps. `mirror`: every robot's reading and command (/robots/readings and
    /robots/commands, one record a tick each); `every`: record those and /scene on every n-th tick only (/world/state,
    /monitor/connectivity, events and violations always); `ranges`: draw each robot's sensing
    range on /scene; `lambda2_every`: compute λ2 on every n-th tick (0: the default for the
    group's size, `tether.connectivity.lambda2_every`)."""

    mirror: bool = True
    every: int = 1
    ranges: bool = False
    lambda2_every: int = 0


@dataclass
class Latest:
    """The world as its latest state showed it: that state's tick, positions, leader and links (the
    next check's previous pairs), the last λ2 computed and its tick, and the first tick recorded."""

    first_tick: int | None = None
    last_tick: int = -1
    positions: np.ndarray | None = None
    leader: int = -1
    pairs: np.ndarray | None = None
    lambda2: tuple[float, int] = (math.nan, -1)


@dataclass
class Steering:
    """Who steers what: the live claims, as the world keeps them (`holders`), every agent that ever
    claimed a robot (each owes its stats at the end) and every robot ever claimed."""

    holders: claims.Holders
    claimants: set[str] = field(default_factory=set)
    steered: set[int] = field(default_factory=set)

    coded: tuple[dict[str, int], np.ndarray] | None = None  # the owners as codes, until the claims change

    @property
    def owners(self) -> dict[int, str]:
        """Robot -> its owner (tether.wire.claims.owner)."""
        return self.holders.owners

    def changed(self) -> None:
        """The claims changed: the owners' codes are out of date."""
        self.coded = None

    def others(self, robots: list[int], agents: list[str]) -> np.ndarray:
        """Whether robot robots[b] has an owner other than agents[b] (a robot that no one holds takes any)."""
        if self.coded is None:
            names = {name: k for k, name in enumerate(sorted(set(self.owners.values())))}
            codes = np.full(max(self.owners, default=-1) + 2, -1, dtype=np.int64)  # (the last: any robot beyond)
            for robot, name in self.owners.items():
                codes[robot] = names[name]
            self.coded = names, codes
        names, codes = self.coded
        at = np.minimum(np.asarray(robots, dtype=np.int64), len(codes) - 1)
        first = agents[0] if agents else ""
        mine = names.get(first, -2) if agents.count(first) == len(agents) else [names.get(a, -2) for a in agents]
        owner = codes[at]
        return (owner >= 0) & (owner != mine)


@dataclass
class Outcome:
    """What the run came to, for the summary: the robots in the group at the start and latest, the
    world's final status, the clock (ns) at the first state and at the final status, the agents'
    stats, the world's decisions on targets and on joins and leaves, and the targets reached."""

    members: tuple[int, int]
    final: Status | None = None
    span: list[int | None] = field(default_factory=lambda: [None, None])
    agents: dict[str, AgentStats] = field(default_factory=dict)
    targets: list[TargetChange] = field(default_factory=list)
    groups: list[GroupChange] = field(default_factory=list)
    reached: list[tuple[int, np.ndarray]] = field(default_factory=list)


class Monitor:
    """Handler: takes bus samples (key, payload), returns log entries."""

    def __init__(self, info: RunInfo, recording: Recording = Recording(), clock: Callable[[], int] = time.time_ns):
        self.info, self.recording, self.clock = info, recording, clock
        self.params = Params.from_dict(info.params)
        self.rids: list[str] = []  # grows with the robots that join (§VII); shared with the events
        self.readings: dict[str, int] = {}  # a robot's reading key -> the robot
        self.commands: dict[str, int] = {}  # a robot's own command key -> the robot
        self.audit = Audit(self.params, info.robots, info.dim, not info.law or info.law["name"] in laws.OWN)
        self.tally, self.travel = Tally(), Travel(info.robots)
        self.lambda2_every = recording.lambda2_every or lambda2_every(info.robots)
        self.reach = float((info.scenario.get("leader") or {}).get("reach") or REACH)
        self.rejections = Rejections(log)
        self.events = Events(self.rids)
        self.latest = Latest()
        self.steering = Steering(claims.Holders(info.run, info.robots, naming=info.robots))
        self.outcome = Outcome((info.known - len(info.departed), info.known - len(info.departed)))
        self.grow(info.known)

    def grow(self, robots: int) -> None:
        """Routes, ids and audit for robots up to `robots` (newcomers keep the run's id width)."""
        run = self.info.run
        for i in range(len(self.rids), robots):
            rid = keys.rid(i, self.info.robots)
            self.rids.append(rid)
            self.readings[keys.reading(run, rid)] = i
            self.commands[keys.command(run, rid)] = i
        self.audit.grow(robots)

    def sampled(self, tick: int) -> bool:
        return tick % self.recording.every == 0

    # ------------------------------------------------------------ samples

    def on_samples(self, samples: list[tuple[str, bytes]]) -> list[r.Entry]:
        """The entries of each (key, payload), in order; each run of robot messages is decoded in
        one batch (its readings, then its commands), routed in one pass over the samples."""
        out: list[r.Entry] = []
        readings, commands = self.readings, self.commands
        run: tuple[list, list, list, list, list, list] = ([], [], [], [], [], [])  # since the last other message
        reading_keys, reading_payloads, reading_robots, command_keys, command_payloads, command_robots = run
        for key, payload in samples:
            robot = readings.get(key)
            if robot is not None:
                reading_keys.append(key)
                reading_payloads.append(payload)
                reading_robots.append(robot)
                continue
            robot = commands.get(key)
            if robot is not None:
                command_keys.append(key)
                command_payloads.append(payload)
                command_robots.append(robot)
                continue
            if reading_keys or command_keys:
                out += self._robots(*run)
                run = ([], [], [], [], [], [])
                reading_keys, reading_payloads, reading_robots, command_keys, command_payloads, command_robots = run
            out += self._other(key, payload)
        if reading_keys or command_keys:
            out += self._robots(*run)
        return out

    def _robots(self, *run: list) -> list[r.Entry]:
        """A run's readings (keys, payloads, robots), then its commands, decoded in one batch each."""
        out: list[r.Entry] = []
        for kind, (where, payloads, robots) in ((Kind.READING, run[:3]), (Kind.COMMAND, run[3:])):
            if not payloads:
                continue
            decoded = (decode_readings if kind == Kind.READING else decode_commands)(payloads, self.info.dim)
            for j, exc in decoded.errors.items():
                out += self.reject(WireError(exc.reason, exc.detail, where[j]))
            if decoded.errors:
                robots, where = [robots[j] for j in decoded.index], [where[j] for j in decoded.index]
            out += self._judged(kind, robots, decoded, where)
        return out

    def _judged(
        self, kind: str, robots: list[int], decoded: ReadingsIn | CommandsIn, where: list[str]
    ) -> list[r.Entry]:
        """The decoded messages of `robots` (on keys `where`), judged by the world's rules
        (`_verdicts`), into the audit; the rejections' entries, and the ticks the audit settles."""
        out: list[r.Entry] = []
        verdicts = self._verdicts(kind, robots, decoded)
        if verdicts:
            for b, exc in sorted(verdicts.items()):
                out += self.reject(WireError(exc.reason, exc.detail, where[b]))
            keep = np.ones(len(robots), dtype=bool)
            keep[list(verdicts)] = False
            decoded, robots = self._keep(decoded, keep), [robot for robot, k in zip(robots, keep) if k]
        if kind == Kind.READING:
            self.audit.take_readings(robots, decoded)  # type: ignore[arg-type]
        else:
            self.audit.take_commands(robots, decoded)  # type: ignore[arg-type]
            out += self._settled(self.audit.settle())  # a tick whose last command came
        return out

    def on_batch(self, key: str, agent: str, payload: bytes) -> list[r.Entry]:
        """An agent's `commands` of a tick: each row judged as a robot's own command is (one
        rejection per row rejected; one for a message that is none, or not its key's agent's)."""
        batch = decode_batch(payload, self.info.dim)
        if batch.agent != agent:
            raise WireError(Rejection.SCHEMA, f"agent {batch.agent[:64]!r} on agent {agent!r}'s key")
        out: list[r.Entry] = []
        robots, steps = batch.robots, batch.steps
        known = (robots >= 0) & (robots < len(self.rids))
        if batch.errors or not known.all():  # (rows judged in their order, as one robot's command each)
            for m in np.flatnonzero(~known | np.isin(np.arange(len(robots)), list(batch.errors))).tolist():
                robot = int(robots[m])
                if m in batch.errors:
                    error = batch.errors[m]
                    out += self.reject(WireError(error.reason, f"robot {robot}: {error.detail}", key))
                else:
                    out += self.reject(WireError(Rejection.UNKNOWN_ROBOT, f"robot {robot}: no robot of this run", key))
            known[list(batch.errors)] = False
            robots, steps = robots[known], steps[known]
        if len(robots):
            rows = len(robots)
            decoded = CommandsIn(list(range(rows)), [batch.tick] * rows, steps, [batch.agent] * rows, {})
            out += self._judged(Kind.COMMAND, robots.tolist(), decoded, [key] * rows)
        return out

    def _verdicts(self, kind: str, robots: list[int], decoded: ReadingsIn | CommandsIn) -> dict[int, WireError]:
        """What the world's own rules reject of the decoded messages, by position: a reading with
        more rows than there are other robots, or not of the tick of the world's latest state; a
        command for no tick of the run or far ahead of the world, or from an agent that does not
        own the robot (a robot whose claims are not in yet takes any)."""
        out: dict[int, WireError] = {}
        ticks, last = np.array(decoded.ticks, dtype=np.int64), self.latest.last_tick
        wrong = ticks >= self.info.ticks
        if isinstance(decoded, ReadingsIn):
            for b in np.flatnonzero(too_many_rows(decoded.readings.counts, len(self.rids))).tolist():
                out[b] = too_many(int(decoded.readings.counts[b]))
            if last >= 0:
                wrong |= ticks != last
        elif last >= 0:
            wrong |= ticks > last + LAG
        for b in np.flatnonzero(wrong).tolist():
            out.setdefault(b, WireError(Rejection.WRONG_TICK, f"tick {ticks[b]}, the world's is {last}"))
        if isinstance(decoded, CommandsIn):
            for b in np.flatnonzero(self.steering.others(robots, decoded.agents)).tolist():
                agent, owner = decoded.agents[b], self.steering.owners[robots[b]]
                out.setdefault(
                    b, WireError(Rejection.NOT_CLAIMANT, f"agent {agent!r} does not own it ({owner!r} does)")
                )
        return out

    @staticmethod
    def _keep(decoded: ReadingsIn | CommandsIn, keep: np.ndarray) -> ReadingsIn | CommandsIn:
        """The decoded messages where `keep` is set."""
        index = [i for i, k in zip(decoded.index, keep) if k]
        ticks = [t for t, k in zip(decoded.ticks, keep) if k]
        if isinstance(decoded, ReadingsIn):
            return ReadingsIn(index, ticks, decoded.readings.select(keep), {})
        return CommandsIn(index, ticks, decoded.steps[keep], [a for a, k in zip(decoded.agents, keep) if k], {})

    def _other(self, key: str, payload: bytes) -> list[r.Entry]:
        parsed = keys.parse(key)
        if parsed is None or parsed.run != self.info.run:
            return self.reject(WireError(Rejection.UNKNOWN_KEY, "not a key of this run", key))
        try:
            if parsed.kind in (Kind.READING, Kind.COMMAND):
                raise WireError(Rejection.UNKNOWN_ROBOT, f"no robot {parsed.rid[:32]!r} in this run")
            if parsed.kind in (Kind.INFO, Kind.CLAIM, Kind.MONITOR, Kind.WORLD):  # queried, or liveliness tokens
                raise WireError(Rejection.UNKNOWN_KEY, f"nothing is put on a {parsed.kind} key")
            if parsed.kind == Kind.COMMANDS:
                return self.on_batch(key, parsed.name, payload)
            if parsed.kind == Kind.STATE:
                return self.on_state(State.decode(payload))
            if parsed.kind == Kind.STATUS:
                return self.on_status(Status.decode(payload))
            if parsed.kind == Kind.STATS:
                stats = AgentStats.decode(payload)
                if stats.agent != parsed.name:
                    raise WireError(Rejection.SCHEMA, f"stats of agent {stats.agent!r} on the key of {parsed.name!r}")
                self.outcome.agents[stats.agent] = stats
                return [self._entry(stats), *self._events(self.events.stats(stats))]
            if parsed.kind == Kind.REGROUP:
                return self.on_group(GroupChange.decode(payload))
            if parsed.kind == Kind.RECORDED:  # a monitor's word to the world: checked, not logged
                Recorded.decode(payload)
                return []
            if parsed.kind == Kind.RETARGET:
                change = TargetChange.decode(payload)
                self.outcome.targets.append(change)
                return [self._entry(change), *self._events(self.events.target(change))]
        except WireError as exc:
            return self.reject(WireError(exc.reason, exc.detail, key))
        return []

    def on_claims(self, samples: list[tuple[str, bool]]) -> list[r.Entry]:
        """A batch of liveliness samples (key, alive): remember every claimant (each owes its stats
        at the end) and who owns each robot, and log who joined and left. A claim on no robot of
        the run is ignored, as the world ignores it."""
        changes: dict[str, tuple[list[int], list[int]]] = {}
        adopted: dict[str, list[int]] = {}
        for key, alive in samples:
            claim = claims.parse(key, self.info.run, len(self.rids), self.info.robots)
            if claim is None:
                continue
            self.steering.claimants.add(claim.agent)
            before = [claim.agent in self.steering.holders.holding(robot) for robot in claim.robots]
            for robot in claim.robots:
                if alive and robot in self.steering.steered and not self.steering.holders.holding(robot):
                    adopted.setdefault(claim.agent, []).append(robot)  # its agent had left: an adoption
                self.steering.steered.add(robot)
            self.steering.holders.apply(claim, alive, key)
            self.steering.changed()
            claimed, released = changes.setdefault(claim.agent, ([], []))
            for robot, held in zip(claim.robots, before):  # (a token may cover robots another covers too)
                if held != (claim.agent in self.steering.holders.holding(robot)):
                    (released if held else claimed).append(robot)
        return self._events(self.events.claims(changes, adopted, self.latest.last_tick))

    def on_status(self, status: Status) -> list[r.Entry]:
        if status.ticks != self.info.ticks or status.live > len(self.rids):
            raise WireError(Rejection.SCHEMA, f"a status of {status.ticks} ticks, {status.live} live robots")
        if status.tick > self.info.ticks:
            raise WireError(Rejection.WRONG_TICK, f"a status at tick {status.tick} of {self.info.ticks}")
        out = [self._entry(status)]
        if status.phase in ("done", "aborted"):
            self.outcome.final, self.outcome.span[1] = status, self.clock()
        return out + self._events(self.events.status(status))

    def on_group(self, change: GroupChange) -> list[r.Entry]:
        """A join or leave the world applied or refused (§VII): newcomers get their routes."""
        if change.robots > len(self.rids):
            self.grow(change.robots)
        self.outcome.groups.append(change)
        if change.applied:
            self.outcome.members = (self.outcome.members[0], change.members)
        return [self._entry(change), *self._events(self.events.group(change))]

    def on_state(self, state: State) -> list[r.Entry]:
        if len(state.positions) > len(self.rids) and len(state.positions) <= self.info.known + MAX_JOIN:
            self.grow(len(state.positions))  # (a decision on the newcomers that did not come)
        n = len(self.rids)
        if state.positions.shape != (n, self.info.dim):
            raise WireError(Rejection.SCHEMA, f"positions of shape {state.positions.shape}")
        if not -1 <= state.leader < n or (len(state.held) and not 0 <= state.held.min() <= state.held.max() < n):
            raise WireError(Rejection.SCHEMA, f"a leader or held robot out of [0, {n})")
        if state.tick > self.info.ticks or (self.latest.last_tick >= 0 and state.tick != self.latest.last_tick + 1):
            raise WireError(Rejection.WRONG_TICK, f"state of tick {state.tick} after {self.latest.last_tick}")
        if self.latest.first_tick is None:
            self.latest.first_tick, self.outcome.span[0] = state.tick, self.clock()
            if state.tick > 0:
                log.warning("recording from tick %d: the ticks before were not seen", state.tick)
        self.latest.last_tick, self.latest.positions, self.latest.leader = state.tick, state.positions, state.leader
        out = self._settled(self.audit.advance(state.tick, state.held, state.present))
        c = check(
            state.tick,
            state.positions,
            self.params.d_max,
            self.latest.pairs,
            with_lambda2=state.tick % self.lambda2_every == 0,
            present=state.present,
        )
        if c.lambda2 == c.lambda2:  # computed this tick (not NaN)
            self.latest.lambda2 = (c.lambda2, c.tick)
        self.latest.pairs = c.pairs
        self.tally.add(c)
        self.travel.add(state.positions, state.leader, state.present)
        out += self._arrival(state)
        if len(c.broken):
            log.warning("tick %d: %d links broke: %s", c.tick, len(c.broken), c.broken[:5].tolist())
        rejected = state.rejected + self.rejections.total
        link = r.Link(
            c,
            len(state.held),
            state.held_steps,
            rejected,
            self.audit.violations,
            self.audit.unaudited,
            *self.latest.lambda2,
            self.travel.to_json(),
            self.audit.over_eq3,
        )
        out += [self._entry(state), self._entry(link)]
        if self.sampled(state.tick):  # a break gets its highlight below, not a full frame: at 10,000
            # robots nearly every tick has one, and a frame is megabytes
            out.append(self._entry(_frame(state, c.pairs, self.info.robots)))
        if len(c.broken):
            out.append(self._entry(r.Broken(state.tick, state.positions, c.broken)))
        return out + self._events(self.events.state(state.tick, c.broken, c.components, state.held, rejected))

    def group_summary(self) -> dict:
        """Robots at start and end, joins and leaves applied, refusals by reason (§VII)."""
        applied = [g for g in self.outcome.groups if g.applied]
        refused = Counter(g.reason for g in self.outcome.groups if not g.applied)
        return {
            "robots_start": self.outcome.members[0],
            "robots_end": self.outcome.members[1],
            "joins": sum(g.kind == "join" for g in applied),
            "leaves": sum(g.kind == "leave" for g in applied),
            "refusals": dict(sorted(refused.items())),
            "group_changes": [
                {
                    "tick": g.tick,
                    "kind": g.kind,
                    "applied": g.applied,
                    "robot": g.robot,
                    **({"reason": g.reason, "detail": g.detail} if not g.applied else {}),
                    "source": g.source,
                }
                for g in self.outcome.groups
            ],
        }

    def _arrival(self, state: State) -> list[r.Entry]:
        """The first tick the leader is within reach of its target (once per target)."""
        target = state.target
        reached = self.outcome.reached
        if target is None or state.leader < 0 or (reached and np.array_equal(reached[-1][1], target)):
            return []
        if not arrived(state.positions[state.leader], target, self.reach):
            return []
        self.outcome.reached.append((state.tick, target.copy()))
        return self._events(self.events.arrived(state.tick, target))

    def on_viewer(self, source: str, point, name: str, kind: str = "target") -> list[r.Entry]:
        """A live viewer asked for a new target (or a join or leave, §VII): the monitor forwards
        it to the world as `name`."""
        asked = {"target": f"target {point}", "join": f"a robot to join at {point}"}.get(
            kind, f"robot {point[0]} to leave"
        )
        return self._events(self.events.viewer(source, f"asked for {asked}; forwarded to the world by {name}"))

    def on_refused(self, source: str, why: str) -> list[r.Entry]:
        return self._events(self.events.viewer(source, why, refused=True))

    def _settled(self, ticks: list[Settled]) -> list[r.Entry]:
        out: list[r.Entry] = []
        for settled in ticks:
            if self.recording.mirror and self.sampled(settled.tick):
                out += [
                    self._entry(r.TickReadings(settled.tick, settled.robots, settled.readings)),
                    self._entry(r.TickCommands(settled.tick, settled.answered, settled.steps, settled.agents)),
                ]
            for v in settled.violations:
                offence = r.Offence(
                    v.tick,
                    v.robot,
                    self.rids[v.robot],
                    v.agent,
                    v.bound,
                    v.step,
                    None if self.latest.positions is None else self.latest.positions[v.robot],
                )
                out += [self._entry(offence), *self._events(self.events.violation(offence))]
        return out

    def close(self) -> list[r.Entry]:
        """The end of the recording: settle the audit of every tick still open."""
        return self._settled(self.audit.close())

    # ------------------------------------------------------------ helpers

    def reject(self, error: WireError) -> list[r.Entry]:
        self.rejections.add(error)
        return self._events(self.events.rejection(error))

    def _entry(self, message: object) -> r.Entry:
        return r.Entry(self.clock(), message)

    def _events(self, events: list[r.Event]) -> list[r.Entry]:
        return [self._entry(e) for e in events]

    def summary(self, mcap: str) -> dict:
        final = self.outcome.final
        rejected: Counter = Counter(self.rejections.counts)
        if final is not None:
            rejected.update(final.rejected)
        faults: Counter = Counter()
        for stats in self.outcome.agents.values():
            rejected.update(stats.rejected)
            faults.update(stats.law_faults)
        seconds = final.seconds if final else 0.0
        ticks = final.tick if final else max(self.latest.last_tick, 0)
        began, ended = self.outcome.span
        recorded = (ended - began) / 1e9 if began is not None and ended is not None else 0.0
        return {
            "run": self.info.run,
            "law": dict(self.info.law),
            "robots": self.info.robots,
            "ticks": ticks,
            "first_tick": self.latest.first_tick,
            **self.tally.to_json(),
            "states_recorded": self.tally.ticks_seen,
            **self.travel.to_json(),
            "held_steps": final.held_steps if final else None,
            "rejected_messages": sum(rejected.values()),
            "rejected_by_reason": dict(rejected),
            "law_faults": dict(faults),
            **self.audit.to_json(),
            "violators": self.audit.violators(self.rids),
            "agents": len(self.outcome.agents),
            **self.group_summary(),
            "targets": [
                {
                    "tick": t.tick,
                    "target": t.target.tolist(),
                    "accepted": t.accepted,
                    "reason": t.reason,
                    "source": t.source,
                }
                for t in self.outcome.targets
            ],
            "reached": [{"tick": tick, "target": target.tolist()} for tick, target in self.outcome.reached],
            "phase": final.phase if final else "incomplete",
            "reason": final.reason if final else "no final status from the world",
            "world_seconds": round(seconds, 3),
            "ticks_per_second": round(ticks / seconds, 2) if seconds else None,
            "monitor_seconds": round(recorded, 3),  # from the first state to the final status, as taken in here
            "recorded_ticks_per_second": round(ticks / max(seconds, recorded), 2) if seconds else None,
            "seed": self.info.seed,
            "recording": asdict(self.recording),
            "mcap": mcap,
            "profile": {
                "world": dict(final.profile) if final else {},
                "agents": {a: dict(s.profile) for a, s in sorted(self.outcome.agents.items())},
                "monitor": {"peak_rss_mb": round(peak_rss_mb(), 1)},
            },
        }


def _frame(state: State, pairs: np.ndarray, robots: int) -> r.Frame:
    """The scene of a state: the robots in the group (§VII), their links, the leader (`robots`:
    the run's first count, which names the robots)."""
    if state.present is None:
        return r.Frame(state.tick, state.positions, state.leader, pairs)
    kept = np.flatnonzero(state.present)
    index = np.full(len(state.positions), -1, dtype=np.int64)
    index[kept] = np.arange(len(kept))
    leader = int(index[state.leader]) if state.leader >= 0 else -1
    rid = keys.rid(state.leader, robots) if state.leader >= 0 else ""
    return r.Frame(state.tick, state.positions[kept], leader, index[pairs].reshape(-1, 2), rid)
