"""The monitor's handler: takes the bus samples of one run and returns the log records that
describe it (topic, schema, JSON, log time): true state and connectivity, the scene, events and
violations. Readings and commands go to the audit (inline, or the helper processes of
monitor/process.py), which mirrors them too. It does no I/O of its own."""

from __future__ import annotations

import logging
import time
from collections import Counter
from dataclasses import asdict, dataclass
from typing import Callable

from monitor import foxglove, mirror, schemas
from monitor.audit import Violation
from monitor.auditor import Inline
from monitor.check import Tally, check, lambda2_every
from tether.profile import peak_rss_mb
from monitor.events import Events
from monitor.process import Shards
from monitor.robots import SCHEMAS, Answer
from monitor.scene import Scene
from tether.errors import WireError
from tether.params import Params
from tether.wire import AgentStats, Rejection, Rejections, RunInfo, State, Status, keys

log = logging.getLogger("tether.monitor")

Record = tuple[str, dict, bytes, int]


@dataclass(frozen=True)
class Recording:
    """What the log keeps. `mirror`: the per-robot readings and commands; `every`: record those and
    /scene on every n-th tick only (/world/state, /monitor/connectivity, events and violations
    always); `ranges`: draw each robot's sensing range on /scene; `lambda2_every`: compute λ2 on
    every n-th tick (0: monitor.check.lambda2_every's default for the group's size)."""

    mirror: bool = True
    every: int = 1
    ranges: bool = False
    lambda2_every: int = 0


class Monitor:
    """Handler: takes bus samples, returns log records (topic, schema, JSON bytes, log time ns)."""

    def __init__(self, info: RunInfo, recording: Recording = Recording(), clock: Callable[[], int] = time.time_ns,
                 audit: Inline | Shards | None = None):
        """`audit`: where readings and commands go to be audited and mirrored (default: inline)."""
        self.info, self.recording, self.clock = info, recording, clock
        self.params = Params.from_dict(info.params)
        self.rids = [keys.rid(i, info.robots) for i in range(info.robots)]
        self.routes = {key: (kind, i, key) for i, rid in enumerate(self.rids)  # the key object itself, so a
                       for kind, key in (("reading", keys.reading(info.run, rid)),  # batch pickles each once
                                         ("command", keys.command(info.run, rid)))}
        self.tally = Tally()
        self.lambda2_every = recording.lambda2_every or lambda2_every(info.robots)
        self.lambda2 = (float("nan"), -1)  # the last λ2 computed, and its tick
        self.previous = None
        self.positions = None
        self.rejections = Rejections(log)
        self.robots = audit or Inline(info.params, self.rids, info.dim, recording.every if recording.mirror else None)
        self.events = Events(self.rids)
        self.scene = Scene(self.params.d_max, self.rids, recording.ranges)
        self.final: Status | None = None
        self.agents: dict[str, AgentStats] = {}
        self.last_tick = -1
        self.claimants: set[str] = set()
        self.span: list[int | None] = [None, None]  # clock (ns) at the first state and at the final status

    def sampled(self, tick: int) -> bool:
        return tick % self.recording.every == 0

    def on_claims(self, samples: list[tuple[str, bool]]) -> list[Record]:
        """A batch of liveliness samples (key, alive): remember every claimant (each owes its stats
        at the end) and log who joined and left."""
        changes: dict[str, tuple[list[int], list[int]]] = {}
        for key, alive in samples:
            parsed = keys.parse(key)
            robot = keys.robot_index(parsed[2]) if parsed is not None and parsed[1] == "claim" else None
            if robot is None:
                continue
            agent = key.rsplit("/", 1)[1]
            self.claimants.add(agent)
            changes.setdefault(agent, ([], []))[0 if alive else 1].append(robot)
        return self._events(self.events.claims(self.clock(), changes))

    def on_sample(self, key: str, payload: bytes) -> list[Record]:
        return self.on_samples([(key, payload)])

    def on_samples(self, samples: list[tuple[str, bytes]]) -> list[Record]:
        """The records of each (key, payload), in order; each run of robot messages (the 2N a tick,
        on the run's own keys) goes to the audit in one call."""
        out, robots, routes, clock = [], [], self.routes, self.clock
        for key, payload in samples:
            route = routes.get(key)
            if route is not None:
                robots.append((*route, payload, clock()))
                continue
            if robots:
                out += self._robots(robots)
                robots = []
            out += self._other(key, payload)
        if robots:
            out += self._robots(robots)
        return out

    def _robots(self, items: list) -> list[Record]:
        """Decoding, audit and mirror happen in the audit process (inline: right here)."""
        self.robots.submit_many(items)
        return [] if self.robots.batch else self.take(self.robots.flush())

    def _other(self, key: str, payload: bytes) -> list[Record]:
        parsed = keys.parse(key)
        if parsed is None or parsed[0] != self.info.run:
            return self.reject(WireError(Rejection.UNKNOWN_KEY, "not a key of this run", key))
        kind, name = parsed[1], parsed[2]
        try:
            if kind in ("reading", "command"):
                robot = keys.robot_index(name)
                if robot is None or robot >= self.info.robots:
                    raise WireError(Rejection.UNKNOWN_ROBOT, f"no robot {name!r} in this run")
                return self._robots([(kind, robot, key, payload, self.clock())])
            if kind == "state":
                return self.on_state(State.decode(payload))
            if kind == "status":
                status = Status.decode(payload)
                ns = self.clock()
                if status.phase in ("done", "aborted"):
                    self.final, self.span[1] = status, ns
                return [(mirror.topic(key), mirror.STATUS_SCHEMA, schemas.dumps(mirror.status_json(status)), ns),
                        *self._events(self.events.status(ns, status))]
            if kind == "stats":
                stats = AgentStats.decode(payload)
                self.agents[stats.agent] = stats
                ns = self.clock()
                return [(mirror.topic(key), mirror.STATS_SCHEMA, schemas.dumps(mirror.stats_json(stats)), ns),
                        *self._events(self.events.stats(ns, stats))]
        except WireError as exc:
            return self.reject(WireError(exc.reason, exc.detail, key))
        return []

    def audited(self, wait: float = 0.0) -> list[Record]:
        """Hand the batch so far to the audit process; record what it has answered."""
        return self.take(self.robots.flush(wait))

    def close_audit(self) -> list[Record]:
        return self.take(self.robots.close())

    def take(self, answers: list[Answer]) -> list[Record]:
        out = []
        for answer in answers:
            out += [(topic, SCHEMAS[title], data, ns) for topic, title, data, ns in answer.records]
            for v in answer.violations:
                out += self.on_violation(Violation.from_json(v))
            for reason, detail, key in answer.rejections:
                out += self.reject(WireError(reason, detail, key))
        return out

    @property
    def violations(self) -> int:
        return self.robots.counts["violations"]

    @property
    def unaudited(self) -> int:
        return self.robots.counts["unaudited"] + getattr(self.robots, "lost", 0)

    def on_violation(self, v: Violation) -> list[Record]:
        ns = self.clock()
        out = [(schemas.VIOLATIONS_TOPIC, schemas.VIOLATION_SCHEMA, schemas.dumps(v.to_json()), ns)]
        if self.positions is not None:
            out.append((schemas.SCENE_TOPIC, foxglove.SCENE_UPDATE_SCHEMA,
                        self.scene.violation(ns, v.tick, v.robot, self.positions[v.robot], v.length), ns))
        return out + self._events(self.events.violation(ns, v))

    def on_state(self, state: State) -> list[Record]:
        if state.positions.shape != (self.info.robots, self.info.dim):
            raise WireError(Rejection.SCHEMA, f"positions of shape {state.positions.shape}")
        if state.tick <= self.last_tick:
            raise WireError(Rejection.WRONG_TICK, f"state of tick {state.tick} after {self.last_tick}")
        self.last_tick, self.positions = state.tick, state.positions
        if self.span[0] is None:
            self.span[0] = self.clock()
        self.robots.advance(state.tick)
        c = check(state.tick, state.positions, self.params.d_max, self.previous,
                  with_lambda2=state.tick % self.lambda2_every == 0)
        if c.lambda2 == c.lambda2:  # computed this tick (not NaN)
            self.lambda2 = (c.lambda2, c.tick)
        self.previous = c.pairs
        self.tally.add(c)
        if len(c.broken):
            log.warning("tick %d: %d links broke: %s", c.tick, len(c.broken), c.broken[:5].tolist())
        ns = self.clock()
        rejected = state.rejected + self.rejections.total
        conn = schemas.connectivity_json(c, len(state.held), state.held_steps, rejected, self.violations,
                                         self.unaudited, self.lambda2)
        out = [(schemas.STATE_TOPIC, schemas.STATE_SCHEMA, schemas.dumps(schemas.state_json(state)), ns),
               (schemas.CONNECTIVITY_TOPIC, schemas.CONNECTIVITY_SCHEMA, schemas.dumps(conn), ns)]
        if self.sampled(state.tick):  # a break gets its highlight below, not a full frame: at 10,000
            # robots nearly every tick has one, and a frame is megabytes of JSON
            out.append((schemas.SCENE_TOPIC, foxglove.SCENE_UPDATE_SCHEMA,
                        self.scene.frame(ns, state.tick, state.positions, state.leader, c.pairs, self.info.dim), ns))
        if len(c.broken):
            out.append((schemas.SCENE_TOPIC, foxglove.SCENE_UPDATE_SCHEMA,
                        self.scene.broken(ns, state.tick, state.positions, c.broken), ns))
        return out + self._events(self.events.state(ns, state.tick, c.broken, c.components, state.held, rejected))

    def reject(self, error: WireError) -> list[Record]:
        self.rejections.add(error)
        return self._events(self.events.rejection(self.clock(), error))

    def _events(self, messages: list[dict]) -> list[Record]:
        return [(schemas.EVENTS_TOPIC, foxglove.LOG_SCHEMA, schemas.dumps(m), m["timestamp"]["sec"] * 1_000_000_000
                 + m["timestamp"]["nsec"]) for m in messages]

    def summary(self, mcap: str) -> dict:
        final = self.final
        rejected = Counter(self.rejections.counts)
        if final is not None:
            rejected.update(final.rejected)
        for stats in self.agents.values():
            rejected.update(stats.rejected)
        seconds = final.seconds if final else 0.0
        ticks = final.tick if final else max(self.last_tick, 0)
        recorded = (self.span[1] - self.span[0]) / 1e9 if None not in self.span else 0.0
        return {"run": self.info.run, "robots": self.info.robots, "ticks": ticks,
                **self.tally.to_json(), "states_recorded": self.tally.ticks_seen,
                "held_steps": final.held_steps if final else None,
                "rejected_messages": sum(rejected.values()), "rejected_by_reason": dict(rejected),
                **self.robots.counts, "unaudited": self.unaudited,
                "agents": len(self.agents), "phase": final.phase if final else "incomplete",
                "reason": final.reason if final else "no final status from the world",
                "world_seconds": round(seconds, 3),
                "ticks_per_second": round(ticks / seconds, 2) if seconds else None,
                "monitor_seconds": round(recorded, 3),  # from the first state to the final status, as taken in here
                "recorded_ticks_per_second": round(ticks / max(seconds, recorded), 2) if seconds else None,
                "seed": self.info.seed, "recording": asdict(self.recording), "mcap": mcap,
                "profile": {"world": dict(final.profile) if final else {},
                            "agents": {a: dict(s.profile) for a, s in sorted(self.agents.items())},
                            "monitor": self.profile()}}

    def profile(self) -> dict:
        """This process's own peak memory (the monitor's workers report theirs in their logs)."""
        return {"peak_rss_mb": round(peak_rss_mb(), 1)}
