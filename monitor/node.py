"""The monitor process: subscribes to all of a run's traffic, checks connectivity of every true
state, audits every robot's step against its bound, and records the MCAP log. It steers nothing
and publishes nothing but its presence."""

from __future__ import annotations

import json
import logging
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import zenoh

from monitor import foxglove, mirror, schemas
from monitor.audit import Audit, Violation
from monitor.auditor import AuditProcess
from monitor.check import Tally, check
from monitor.events import Events
from monitor.recorder import Recorder
from monitor.runinfo import metadata
from monitor.scene import Scene
from tether import bus
from tether.errors import WireError
from tether.params import Params
from tether.wire import AgentStats, Command, Reading, Rejection, Rejections, RunInfo, State, Status, keys

log = logging.getLogger("tether.monitor")

Record = tuple[str, dict, bytes, int]


@dataclass(frozen=True)
class Recording:
    """What the log keeps. `mirror`: the per-robot readings and commands; `every`: record those and
    /scene on every n-th tick only (/world/state, /monitor/connectivity, events and violations
    always); `ranges`: draw each robot's sensing range on /scene."""

    mirror: bool = True
    every: int = 1
    ranges: bool = False


class Monitor:
    """Handler: takes bus samples, returns log records (topic, schema, JSON bytes, log time ns)."""

    def __init__(self, info: RunInfo, recording: Recording = Recording(), clock: Callable[[], int] = time.time_ns,
                 audit_process: bool = False):
        self.info, self.recording, self.clock = info, recording, clock
        self.params = Params.from_dict(info.params)
        self.rids = [keys.rid(i, info.robots) for i in range(info.robots)]
        self.tally = Tally()
        self.previous = None
        self.positions = None
        self.rejections = Rejections(log)
        self.audit = AuditProcess(info.params, self.rids) if audit_process else Audit(self.params, self.rids)
        self.inline = not audit_process
        self.events = Events(self.rids)
        self.scene = Scene(self.params.d_max, self.rids, recording.ranges)
        self.final: Status | None = None
        self.agents: dict[str, AgentStats] = {}
        self.seen: Counter = Counter()
        self.last_tick = -1
        self.claimants: set[str] = set()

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
        parsed = keys.parse(key)
        if parsed is None or parsed[0] != self.info.run:
            return self.reject(WireError(Rejection.UNKNOWN_KEY, "not a key of this run", key))
        kind, name = parsed[1], parsed[2]
        self.seen[kind] += 1
        try:
            if kind in ("reading", "command"):
                robot = keys.robot_index(name)
                if robot is None or robot >= self.info.robots:
                    raise WireError(Rejection.UNKNOWN_ROBOT, f"no robot {name!r} in this run")
                return self.on_robot(kind, robot, key, payload)
            if kind == "state":
                return self.on_state(State.decode(payload))
            if kind == "status":
                status = Status.decode(payload)
                if status.phase in ("done", "aborted"):
                    self.final = status
                ns = self.clock()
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

    def on_robot(self, kind: str, robot: int, key: str, payload: bytes) -> list[Record]:
        if kind == "reading":
            message = Reading.decode(payload)
            if message.dim != self.info.dim:
                raise WireError(Rejection.SCHEMA, f"reading is {message.dim}D in a {self.info.dim}D run")
        else:
            message = Command.decode(payload)
        out = []
        if not self.inline:
            (self.audit.reading if kind == "reading" else self.audit.command)(robot, payload)
        else:
            violation = (self.audit.reading if kind == "reading" else self.audit.command)(robot, message)
            out = self.on_violation(violation) if violation is not None else []
        if self.recording.mirror and self.sampled(message.tick):
            body = mirror.reading_json(message) if kind == "reading" else mirror.command_json(message)
            schema = mirror.READING_SCHEMA if kind == "reading" else mirror.COMMAND_SCHEMA
            out.append((mirror.topic(key), schema, schemas.dumps(body), self.clock()))
        return out

    def audited(self, wait: float = 0.0) -> list[Record]:
        """Hand the batch to the audit process and record the violations it has found so far."""
        if self.inline:
            return []
        self.audit.send()
        return [r for v in self.audit.results(wait) for r in self.on_violation(v)]

    def close_audit(self) -> list[Record]:
        if self.inline:
            self.audit.close()
            return []
        return [r for v in self.audit.close() for r in self.on_violation(v)]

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
        self.audit.advance(state.tick)
        c = check(state.tick, state.positions, self.params.d_max, self.previous)
        self.previous = c.pairs
        self.tally.add(c)
        if len(c.broken):
            log.warning("tick %d: %d links broke: %s", c.tick, len(c.broken), c.broken[:5].tolist())
        ns = self.clock()
        rejected = state.rejected + self.rejections.total
        conn = schemas.connectivity_json(c, len(state.held), state.held_steps, rejected, self.audit.violations,
                                         self.audit.unaudited)
        out = [(schemas.STATE_TOPIC, schemas.STATE_SCHEMA, schemas.dumps(schemas.state_json(state)), ns),
               (schemas.CONNECTIVITY_TOPIC, schemas.CONNECTIVITY_SCHEMA, schemas.dumps(conn), ns)]
        if self.sampled(state.tick) or len(c.broken):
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
        return {"run": self.info.run, "robots": self.info.robots, "ticks": ticks,
                **self.tally.to_json(), "states_recorded": self.tally.ticks_seen,
                "held_steps": final.held_steps if final else None,
                "rejected_messages": sum(rejected.values()), "rejected_by_reason": dict(rejected),
                **self.audit.to_json(),
                "agents": len(self.agents), "phase": final.phase if final else "incomplete",
                "reason": final.reason if final else "no final status from the world",
                "world_seconds": round(seconds, 3),
                "ticks_per_second": round(ticks / seconds, 2) if seconds else None,
                "seed": self.info.seed, "recording": asdict(self.recording), "mcap": mcap}


def main(conf: zenoh.Config, run: str, out: str | Path, summary: str | Path | None = None,
         info_timeout: float = 30.0, grace: float = 2.0, name: str | None = None,
         recording: Recording = Recording()) -> dict:
    """Record one run until the world's final status (plus `grace` s for agents' stats)."""
    keys.check_run(run)
    with bus.open_session(conf) as session:
        info = bus.fetch_info(session, run, info_timeout)
        monitor = Monitor(info, recording, audit_process=True)
        for rid in monitor.rids:
            session.declare_keyexpr(keys.reading(run, rid))
            session.declare_keyexpr(keys.command(run, rid))
        traffic = bus.subscriber(session, keys.everything(run))
        claims = session.liveliness().declare_subscriber(
            keys.claims(run), zenoh.handlers.FifoChannel(bus.FIFO_CAPACITY), history=True)
        recorder = Recorder(out)
        for record_name, data in metadata(info, asdict(recording)).items():
            recorder.metadata(record_name, data)
        recorder.flush()
        token = session.liveliness().declare_token(keys.monitor(run, name or f"m{session.zid()}"))
        idle, until = bus.Idle(), None
        try:
            while until is None or time.monotonic() < until:
                samples = bus.drain(traffic, limit=4096)
                for sample in samples:
                    for topic, schema, data, ns in monitor.on_sample(str(sample.key_expr), sample.payload.to_bytes()):
                        recorder.write(topic, schema, data, ns)
                changes = [(str(s.key_expr), s.kind == zenoh.SampleKind.PUT) for s in bus.drain(claims)]
                for topic, schema, data, ns in monitor.on_claims(changes) if changes else ():
                    recorder.write(topic, schema, data, ns)
                for topic, schema, data, ns in monitor.audited():
                    recorder.write(topic, schema, data, ns)
                recorder.maybe_flush()
                if monitor.final is not None and until is None:
                    until = time.monotonic() + grace
                if until is not None and monitor.claimants <= set(monitor.agents):
                    until = min(until, time.monotonic() + 0.05)
                idle.busy() if samples else idle.wait()
        except KeyboardInterrupt:
            log.info("monitor interrupted; closing the log")
        finally:
            token.undeclare()
            for topic, schema, data, ns in monitor.close_audit():
                recorder.write(topic, schema, data, ns)
            result = monitor.summary(str(out))
            recorder.metadata("summary", result)
            recorder.close()
        size = Path(out).stat().st_size
        result.update(mcap_bytes=size, bytes_per_tick=round(size / max(monitor.tally.ticks_seen, 1)))
        if summary is not None:
            Path(summary).parent.mkdir(parents=True, exist_ok=True)
            Path(summary).write_text(json.dumps(result, indent=2) + "\n")
        return result
