"""The monitor process: subscribes to all of a run's traffic, checks connectivity of every true
state, audits every robot's step against its bound, and records the MCAP log. It steers nothing
and publishes nothing but its presence."""

from __future__ import annotations

import json
import logging
import multiprocessing
import time
from dataclasses import asdict
from pathlib import Path

import zenoh

from monitor.auditor import Auditor, Inline, Local, LogWriter
from monitor.handler import Monitor, Recording
from monitor.process import Shards, Worker
from monitor.runinfo import metadata
from tether import bus
from tether.errors import RunError
from tether.wire import keys

log = logging.getLogger("tether.monitor")
__all__ = ["Monitor", "Recording", "main"]
BACKLOG_TICKS = 1024
AUDIT_SHARDS = 1  # auditor processes above INLINE_UP_TO robots (robot r in shard r % AUDIT_SHARDS)
INLINE_UP_TO = 64  # robots up to which the loop audits and writes the log itself (see helpers_for)
WAKE = 2e-3  # seconds the loop sleeps at most with nothing arriving (it hands batches on meanwhile)
FLUSH_EVERY = 0.5  # seconds between chunks written to disk: what a SIGKILL can lose


def backlog(robots: int, ticks: int = BACKLOG_TICKS) -> int:
    """FIFO capacity for about `ticks` ticks of traffic (2N + a few messages each), at most 2^20
    samples. A monitor that falls that far behind holds the run back (BLOCK congestion control)."""
    return min(max(1024, ticks * (2 * robots + 8)), 1 << 20)


def helpers_for(robots: int) -> int:
    """Auditor processes by default: none up to INLINE_UP_TO robots, where the pipes and the
    processes' wake-ups cost more than they spare the loop."""
    return 0 if robots <= INLINE_UP_TO else AUDIT_SHARDS


def helpers(info, rids: list[str], out: str, every: int | None, processes: int) -> tuple[Worker, list[Worker]]:
    """The log writer and `processes` auditors, each auditor feeding the log writer its mirror."""
    feeds = [multiprocessing.get_context("spawn").Pipe(duplex=False) for _ in range(processes)]
    recorder = Worker(LogWriter, out, FLUSH_EVERY, tuple(end for end, _ in feeds))
    shards: list[Worker] = []
    try:
        for end, feed in feeds:
            end.close()  # the log writer holds it now; each feed ends when its auditor closes it
            shards.append(Worker(Auditor, info.params, rids, info.dim, every, feed))
            feed.close()
    except RunError:
        for _, feed in feeds:
            feed.close()
        for worker in (*shards, recorder):
            worker.finish()
        raise
    return recorder, shards


def main(conf: zenoh.Config, run: str, out: str | Path, summary: str | Path | None = None,
         info_timeout: float = 30.0, grace: float = 2.0, name: str | None = None,
         recording: Recording = Recording(), orphan_timeout: float = 10.0,
         audit_processes: int | None = None) -> dict:
    """Record one run until the world's final status (plus `grace` s for agents' stats), or until
    the world has been gone for `orphan_timeout` seconds (the log then says it is incomplete).
    `audit_processes`: auditor processes beside the loop (0: the loop audits and writes the log
    itself; None: helpers_for the run's size)."""
    keys.check_run(run)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    with bus.open_session(conf) as session:
        info = bus.fetch_info(session, run, info_timeout)
        rids = [keys.rid(i, info.robots) for i in range(info.robots)]
        every = recording.every if recording.mirror else None
        processes = helpers_for(info.robots) if audit_processes is None else audit_processes
        if processes:
            recorder, shards = helpers(info, rids, str(out), every, processes)
            audit = Shards(shards)
        else:  # small runs: one process does it all, and nothing crosses a pipe
            recorder, shards = Local(str(out), FLUSH_EVERY), []
            audit = Inline(info.params, rids, info.dim, every, batch=True)
        monitor = Monitor(info, recording, audit=audit)
        for record_name, data in metadata(info, asdict(recording)).items():
            recorder.metadata(record_name, data)
        declared = bus.declare_keys(session, (key for rid in monitor.rids  # noqa: F841 (kept alive)
                                              for key in (keys.reading(run, rid), keys.command(run, rid))))
        depth = backlog(info.robots)
        traffic = bus.Pump(bus.subscriber(session, keys.everything(run), capacity=depth), capacity=depth,
                           name="tether-traffic")
        claims = session.liveliness().declare_subscriber(
            keys.claims(run), zenoh.handlers.FifoChannel(bus.FIFO_CAPACITY), history=True)
        token = session.liveliness().declare_token(keys.monitor(run, name or f"m{session.zid()}"))
        world = bus.Watch(session, keys.world_alive(run), orphan_timeout, info_timeout)
        bus.settle()
        until, cpu_from, cpu_to = None, None, None
        try:
            while until is None or time.monotonic() < until:
                samples = traffic.take(timeout=WAKE, limit=4096)
                if cpu_from is None and monitor.positions is not None:
                    cpu_from = time.process_time()  # the run's own cost starts with its first state
                records = monitor.on_samples([(str(s.key_expr), s.payload.to_bytes()) for s in samples])
                changes = [(str(s.key_expr), s.kind == zenoh.SampleKind.PUT) for s in bus.drain(claims)]
                if changes:
                    records += monitor.on_claims(changes)
                recorder.write(records)
                recorder.write(monitor.audited())
                recorder.flush()
                if monitor.final is not None and until is None:
                    until = time.monotonic() + grace
                    cpu_to = time.process_time()  # the run's cost ends with its final status, not with the
                    # end of the run's claims (at 10,000 robots, as many liveliness deletions)
                if until is not None and monitor.claimants <= set(monitor.agents):
                    until = min(until, time.monotonic() + 0.05)
                if until is None and not samples and world.lost():  # a backlog still holds the world's words
                    log.warning("the world of run %s is gone for %g s; closing the log", run, orphan_timeout)
                    break
        except KeyboardInterrupt:
            log.info("monitor interrupted; closing the log")
        finally:
            traffic.close()
            token.undeclare()
            recorder.write(monitor.close_audit())
            audit.finish()
            result = monitor.summary(str(out))
            cpu_now = time.process_time()
            result["profile"]["monitor"].update(cpu_seconds=round((cpu_to or cpu_now) - (cpu_from or cpu_now), 6),
                                                workers_cpu_seconds=round(sum(w.cpu for w in (*shards, recorder)), 6))
            recorder.metadata("summary", result)
            recorder.finish()
        size = Path(out).stat().st_size
        result.update(mcap_bytes=size, bytes_per_tick=round(size / max(monitor.tally.ticks_seen, 1)))
        if summary is not None:
            Path(summary).parent.mkdir(parents=True, exist_ok=True)
            Path(summary).write_text(json.dumps(result, indent=2) + "\n")
        return result
