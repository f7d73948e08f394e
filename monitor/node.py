"""The monitor process: subscribes to all of a run's traffic, checks connectivity of every true
state, and records the MCAP log. It steers nothing and publishes nothing but its presence."""

from __future__ import annotations

import json
import logging
import time
from collections import Counter
from pathlib import Path

import zenoh

from monitor import schemas
from monitor.check import Tally, check
from monitor.recorder import Recorder
from tether import bus
from tether.errors import WireError
from tether.wire import AgentStats, Rejection, Rejections, RunInfo, State, Status, keys

log = logging.getLogger("tether.monitor")


class Monitor:
    """Handler: takes bus samples, returns log records (topic, schema, JSON bytes)."""

    def __init__(self, info: RunInfo):
        self.info = info
        self.d_max = float(info.params["d_max"])
        self.tally = Tally()
        self.previous = None
        self.rejections = Rejections(log)
        self.final: Status | None = None
        self.agents: dict[str, AgentStats] = {}
        self.seen: Counter = Counter()
        self.last_tick = -1
        self.claimants: set[str] = set()

    def on_claim(self, key: str) -> None:
        """Remember every agent that ever claimed a robot: each owes its stats at the end."""
        parsed = keys.parse(key)
        if parsed is not None and parsed[1] == "claim":
            self.claimants.add(key.rsplit("/", 1)[1])

    def on_sample(self, key: str, payload: bytes) -> list[tuple[str, dict, bytes]]:
        parsed = keys.parse(key)
        if parsed is None or parsed[0] != self.info.run:
            self.rejections.add(WireError(Rejection.UNKNOWN_KEY, "not a key of this run", key))
            return []
        kind = parsed[1]
        self.seen[kind] += 1
        try:
            if kind == "state":
                return self.on_state(State.decode(payload), key)
            if kind == "status":
                status = Status.decode(payload)
                if status.phase in ("done", "aborted"):
                    self.final = status
            elif kind == "stats":
                stats = AgentStats.decode(payload)
                self.agents[stats.agent] = stats
        except WireError as exc:
            self.rejections.add(WireError(exc.reason, exc.detail, key))
        return []

    def on_state(self, state: State, key: str) -> list[tuple[str, dict, bytes]]:
        if state.positions.shape != (self.info.robots, self.info.dim):
            raise WireError(Rejection.SCHEMA, f"positions of shape {state.positions.shape}", key)
        if state.tick <= self.last_tick:
            raise WireError(Rejection.WRONG_TICK, f"state of tick {state.tick} after {self.last_tick}", key)
        self.last_tick = state.tick
        c = check(state.tick, state.positions, self.d_max, self.previous)
        self.previous = c.pairs
        self.tally.add(c)
        if len(c.broken):
            log.warning("tick %d: %d links broke: %s", c.tick, len(c.broken), c.broken[:5].tolist())
        return [(schemas.STATE_TOPIC, schemas.STATE_SCHEMA, schemas.dumps(schemas.state_json(state))),
                (schemas.CONNECTIVITY_TOPIC, schemas.CONNECTIVITY_SCHEMA, schemas.dumps(schemas.connectivity_json(c)))]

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
                "agents": len(self.agents), "phase": final.phase if final else "incomplete",
                "reason": final.reason if final else "no final status from the world",
                "world_seconds": round(seconds, 3),
                "ticks_per_second": round(ticks / seconds, 2) if seconds else None,
                "seed": self.info.seed, "mcap": mcap}


def main(conf: zenoh.Config, run: str, out: str | Path, summary: str | Path | None = None,
         info_timeout: float = 30.0, grace: float = 2.0, name: str | None = None) -> dict:
    """Record one run until the world's final status (plus `grace` s for agents' stats)."""
    keys.check_run(run)
    with bus.open_session(conf) as session:
        info = bus.fetch_info(session, run, info_timeout)
        monitor = Monitor(info)
        for rid in (keys.rid(i, info.robots) for i in range(info.robots)):
            session.declare_keyexpr(keys.reading(run, rid))
            session.declare_keyexpr(keys.command(run, rid))
        traffic = bus.subscriber(session, keys.everything(run))
        claims = session.liveliness().declare_subscriber(
            keys.claims(run), zenoh.handlers.FifoChannel(bus.FIFO_CAPACITY), history=True)
        recorder = Recorder(out)
        recorder.metadata("run", {"run": run, "seed": info.seed, "robots": info.robots, "dim": info.dim,
                                  "ticks": info.ticks})
        recorder.metadata("scenario", info.scenario)
        recorder.metadata("params", info.params)
        token = session.liveliness().declare_token(keys.monitor(run, name or f"m{session.zid()}"))
        idle, until = bus.Idle(), None
        try:
            while until is None or time.monotonic() < until:
                samples = bus.drain(traffic, limit=4096)
                for sample in samples:
                    for topic, schema, data in monitor.on_sample(str(sample.key_expr), sample.payload.to_bytes()):
                        recorder.write(topic, schema, data)
                for sample in bus.drain(claims):
                    monitor.on_claim(str(sample.key_expr))
                if monitor.final is not None and until is None:
                    until = time.monotonic() + grace
                if until is not None and monitor.claimants <= set(monitor.agents):
                    until = min(until, time.monotonic() + 0.05)
                idle.busy() if samples else idle.wait()
        except KeyboardInterrupt:
            log.info("monitor interrupted; closing the log")
        finally:
            token.undeclare()
            recorder.close()
        result = monitor.summary(str(out))
        if summary is not None:
            Path(summary).parent.mkdir(parents=True, exist_ok=True)
            Path(summary).write_text(json.dumps(result, indent=2) + "\n")
        return result

