"""The monitor process: subscribes to all of a run's traffic, hands it to the handler (the audit
of every step, the connectivity of every state) and writes what it answers to the log, and to
live viewers if it serves them (whose new targets it forwards to the world). It steers nothing.
A monitor that finds at its --out the log of a monitor of this run that stopped before the run
ended writes the next segment of it instead (`tether.monitor.analysis.segments`)."""

from __future__ import annotations

import json
import logging
import os
import pickle
import time
from contextlib import closing
from dataclasses import asdict
from pathlib import Path

import numpy as np
import zenoh

from tether import bus
from tether.monitor.analysis import segments
from tether.monitor.analysis.inspect import not_reproducible
from tether.monitor.live.handler import Monitor, Recording
from tether.monitor.log import records as r
from tether.monitor.log.live import LiveView
from tether.monitor.log.recorder import Recorder
from tether.monitor.log.runinfo import SUMMARY, metadata
from tether.monitor.log.scene import Scene
from tether.warm import Role, warm
from tether.wire import GroupRequest, Recorded, Target, keys
from tether.wire.messages import JOIN, LEAVE

log = logging.getLogger("tether.monitor")
BACKLOG_TICKS = 1024
WAKE = 2e-3  # seconds the loop sleeps at most with nothing arriving, once the run is done
TICK_WAIT = 0.02  # seconds the loop sleeps at most for the next state while the run goes on
WAIT_BELOW = 256  # samples waiting: with as many, the loop takes them at once, without waiting for a state
FLUSH_EVERY = 0.5  # seconds between chunks written to disk: what a SIGKILL can lose
THROTTLE = "TETHER_MONITOR_THROTTLE"  # (tests) seconds this monitor sleeps per tick it records: a slow monitor
CAPTURE = "TETHER_MONITOR_CAPTURE"  # a path: pickle what the handler took in, for tools/monitor_replay.py


def backlog(robots: int, ticks: int = BACKLOG_TICKS) -> int:
    """FIFO capacity for about `ticks` ticks of traffic (2N + a few messages each), at most 2^20
    samples. A monitor that falls that far behind holds the run back (BLOCK congestion control)."""
    return min(max(1024, ticks * (2 * robots + 8)), 1 << 20)


def segment_of(out: Path, info) -> tuple[Path, dict]:
    """Where to record, and the `segment` metadata if that is the next segment of `out`'s chain."""
    before = segments.previous(out, info)
    if before is None:
        return out, {}
    path = segments.path_of(out, before.index + 1)
    log.warning(
        "%s holds run %s up to tick %d, from a monitor that stopped before the run ended: recording into %s",
        before.path,
        info.run,
        before.last_tick,
        path,
    )
    first = str(before.segment.get("first") or out.name)
    return path, {
        "index": before.index + 1,
        "previous": before.path.name,
        "previous_last_tick": before.last_tick,
        "first": first,
    }


def opening(monitor: Monitor, info, segment: dict) -> list[r.Entry]:
    """The events of a log's first state: where a resumed world took the run up, and the gap since
    the segment before."""
    tick, out = monitor.latest.first_tick, []
    if info.resumed:
        text = f"the world resumed the run at tick {info.resumed['tick']} from {info.resumed['log']}"
        out.append(r.Event(r.INFO, text, "world/resume"))
    if segment:
        gap, last = segments.gap(segment, tick), segment["previous_last_tick"]
        text = (
            f"recording resumed at tick {tick} after a gap since tick {last}: ticks {gap[0]}..{gap[1]} were not"
            f" recorded (the ticks before are in {segment['previous']})"
            if gap
            else f"recording resumed at tick {tick}, continuing {segment['previous']} (to tick {last}): no tick missing"
        )
        out.append(r.Event(r.WARNING if gap else r.INFO, text, "monitor/segment"))
    return [r.Entry(monitor.clock(), e) for e in out]


def main(
    conf: zenoh.Config,
    run: str,
    out: str | Path,
    summary: str | Path | None = None,
    info_timeout: float = 30.0,
    grace: float = 2.0,
    name: str | None = None,
    recording: Recording = Recording(),
    orphan_timeout: float = 10.0,
    live: tuple[str, int] | None = None,
) -> dict:
    """Record one run until the world's final status (plus `grace` s for agents' stats), or until
    the world has been gone for `orphan_timeout` seconds (the log then says it is incomplete).
    With `live` (host, port), serve it to Foxglove viewers too, and forward their new targets."""
    keys.check_name(run)
    with bus.Held() as kept, bus.open_session(conf) as session:  # (closed first: see bus.Held)
        info = bus.fetch_info(session, run, info_timeout)
        warm(Role.MONITOR, (info.dim,))  # the run's kernels, before its token lets the world start
        monitor = Monitor(info, recording)
        me = name or f"m{session.zid()}"
        out, segment = segment_of(Path(out), info)
        view = None if live is None else LiveView(info.dim, *live, name=f"tether {run}")
        if view is not None:
            kept.callback(view.stop)  # (last: after the log is closed)
        scene = Scene(monitor.params.d_max, monitor.rids, recording.ranges)
        recorder = kept.enter_context(closing(Recorder(out, scene, FLUSH_EVERY, view)))  # (closed once: Recorder.close)
        for record, data in metadata(info, asdict(recording), segment).items():
            recorder.metadata(record, data)
        # the readings' keys, for zenoh to route each once (kept alive, and undeclared, by kept); not
        # the robots' own command keys, which only a robot's own controller puts on (docs/performance.md)
        bus.declare_keys(session, monitor.readings, kept.keep_keys(session, []))
        depth = backlog(info.robots)
        everything = kept.keep(bus.subscriber(session, keys.everything(run), capacity=depth))
        traffic = kept.enter_context(closing(bus.Pump(everything, capacity=depth, name="tether-traffic")))
        fifo: zenoh.handlers.FifoChannel[zenoh.Sample] = zenoh.handlers.FifoChannel(bus.FIFO_CAPACITY)
        claims = kept.keep(session.liveliness().declare_subscriber(keys.claims(run), fifo, history=True))
        forward = kept.keep(bus.publisher(session, keys.target(run, me))) if view is not None else None
        regroup = kept.keep(bus.publisher(session, keys.request(run, me))) if view is not None else None
        said = kept.keep(  # the last tick recorded, for the world's lag (its own subscriber need not hear it)
            bus.publisher(session, keys.recorded(run, me), local=False)
        )
        state_key = keys.state(run)
        throttle, told, backlog_max = float(os.environ.get(THROTTLE) or 0.0), -1, 0
        capture: list | None = [] if os.environ.get(CAPTURE) else None
        world = bus.Watch(session, keys.world_alive(run), orphan_timeout, info_timeout)
        kept.keep(world.sub)
        bus.settle()
        # last: the world starts once it sees the token, and this monitor is then in its loop
        token = kept.keep(session.liveliness().declare_token(keys.monitor(run, me)))
        until, cpu_from, cpu_to, opened = None, None, None, False
        try:
            while until is None or time.monotonic() < until:
                # once a tick: the loop sleeps until the world's next state (the tick's readings and
                # commands came before it), so a tick is decoded, audited and written in one pass
                ticking = monitor.outcome.final is None and len(traffic.items) < WAIT_BELOW
                samples = traffic.take(
                    timeout=TICK_WAIT if ticking else WAKE, limit=4096, until=state_key if ticking else None
                )
                if cpu_from is None and monitor.latest.positions is not None:
                    cpu_from = time.process_time()  # the run's own cost starts with its first state
                changes = [(str(s.key_expr), s.kind == zenoh.SampleKind.PUT) for s in bus.drain(claims)]
                entries = (
                    monitor.on_claims(changes) if changes else []
                )  # first: a new owner's commands follow its token
                taken = [(str(s.key_expr), s.payload.to_bytes()) for s in samples]
                if capture is not None:
                    capture.append((changes, taken))
                entries += monitor.on_samples(taken)
                if not opened and monitor.latest.first_tick is not None:
                    entries, opened = entries + opening(monitor, info, segment), True
                if view is not None and forward is not None and regroup is not None:
                    for source, point in view.wanted():
                        forward.put(Target(np.array(point), f"{me} {source}").encode())
                        entries += monitor.on_viewer(source, point, me)
                    for source, kind, what in view.requests():  # joins and leaves (§VII), judged by the world
                        regroup.put(_request(kind, what, f"{me} {source}").encode())
                        entries += monitor.on_viewer(source, what, me, kind)
                    for source, why in view.refusals():
                        entries += monitor.on_refused(source, why)
                recorder.write(entries)
                backlog_max = max(backlog_max, len(traffic.items))
                if monitor.latest.last_tick > told:
                    if throttle:
                        time.sleep(throttle * (monitor.latest.last_tick - told if told >= 0 else 1))
                    told = monitor.latest.last_tick
                    said.put(Recorded(told).encode())
                if monitor.outcome.final is not None and until is None:
                    until = time.monotonic() + grace
                    cpu_to = time.process_time()  # the run's cost ends with its final status, not with the
                    # end of the run's claims (at 10,000 robots, as many liveliness deletions)
                if until is not None and monitor.steering.claimants <= set(monitor.outcome.agents):
                    until = min(until, time.monotonic() + 0.05)
                if until is None and not samples and world.lost():  # a backlog still holds the world's words
                    log.warning("the world of run %s is gone for %g s; closing the log", run, orphan_timeout)
                    break
        except KeyboardInterrupt:
            log.info("monitor interrupted; closing the log")
        finally:
            traffic.close()
            token.undeclare()
            recorder.write(monitor.close())
            result = monitor.summary(str(out))
            if info.resumed:  # the world's seconds and rates count from the tick it resumed at
                result["resumed"] = dict(info.resumed)
                done, seconds = result["ticks"] - int(info.resumed["tick"]), result["world_seconds"]
                result["ticks_per_second"] = round(done / seconds, 2) if seconds else None
                rate = max(seconds, result["monitor_seconds"])
                result["recorded_ticks_per_second"] = round(done / rate, 2) if seconds else None
            if segment:
                result["segment"] = {**segment, "gap": segments.gap(segment, monitor.latest.first_tick)}
            result["not_reproducible"] = not_reproducible(result["held_steps"])  # in words, or None
            now = time.process_time()
            result["profile"]["monitor"]["cpu_seconds"] = round((cpu_to or now) - (cpu_from or now), 6)
            result["profile"]["monitor"]["backlog_max"] = backlog_max  # the most samples waiting in its queue
            recorder.metadata(SUMMARY, result)
            recorder.close()
            if capture is not None:
                with open(os.environ[CAPTURE], "wb") as f:
                    pickle.dump((info, asdict(recording), capture), f)
        size = Path(out).stat().st_size
        result.update(mcap_bytes=size, bytes_per_tick=round(size / max(monitor.tally.ticks_seen, 1)))
        if summary is not None:  # a segment's summary is the segment's too: x.1.json beside x.1.mcap
            summary = segments.path_of(Path(summary), segment.get("index", 0))
            summary.parent.mkdir(parents=True, exist_ok=True)
            summary.write_text(json.dumps(result, indent=2) + "\n")
        return result


def _request(kind: str, what, source: str) -> GroupRequest:
    """A viewer's join (a point) or leave ((robot, split)) as the wire's request."""
    if kind == JOIN:
        return GroupRequest(JOIN, np.array(what, dtype=float), source=source)
    robot, split = what
    return GroupRequest(LEAVE, robot=robot, split=split, source=source)
