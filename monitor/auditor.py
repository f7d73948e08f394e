"""What the monitor's helper processes do (monitor/process.py runs them). The *auditor*
decodes, audits and mirrors (protobuf) every reading and command (monitor/robots.py); robot r goes
to auditor r % K, which sends its mirror straight to the log writer down a pipe of its own (a
*feed*) and answers the loop only with violations, rejections and counts. The *log writer*
writes the MCAP log: the loop's own records and the auditors' feeds. If the monitor dies, the log
writer writes what it has and leaves the log without its summary, as a SIGKILL of both would:
readable, and marked cut short. `Inline` is both in-process, returning the records instead
(tests). Per-robot work is what costs (2N messages a tick); split over processes, it keeps pace
with the agents on a loaded machine."""

from __future__ import annotations

import logging
import time
from multiprocessing.connection import Connection, wait

from monitor import foxglove, mirror, schemas
from monitor.recorder import Recorder
from monitor.robots import ADVANCE, CLOSE, FINISH, Answer, RobotTraffic

log = logging.getLogger("tether.monitor")
WRITE, METADATA = "write", "metadata"  # the log writer's items besides FINISH (see monitor/process.py)
SEND_EVERY = 20e-3  # seconds a batch may wait in the loop before it is audited (sent down the pipe, or
#   handled inline): larger batches mean fewer pipe hops and more robots per numpy call
SEND_AT = 4096      # items that make a batch at once
FEED_TIMEOUT = 60.0  # seconds the log writer waits, at the end, for the auditors' last records
SCHEMAS = {s["title"]: s for s in (foxglove.SCENE_UPDATE_SCHEMA, foxglove.LOG_SCHEMA, schemas.STATE_SCHEMA,
                                   schemas.CONNECTIVITY_SCHEMA, schemas.VIOLATION_SCHEMA, mirror.READING_SCHEMA,
                                   mirror.COMMAND_SCHEMA, mirror.STATUS_SCHEMA, mirror.STATS_SCHEMA)}


class Auditor:
    """Helper: decodes, audits and mirrors the robots' messages; sends the mirror down `feed`
    (to the log writer) and answers violations, rejections and counts."""

    feeds: tuple = ()  # it reads no feed itself (see LogWriter)

    def __init__(self, params: dict, rids: list[str], dim: int, every: int | None, feed: Connection):
        self.traffic, self.feed = RobotTraffic(params, rids, dim, every), feed

    def handle(self, batch: list) -> Answer:
        answer = self.traffic.handle([item for item in batch if item[0] != FINISH])
        answer.finished = any(item[0] == FINISH for item in batch)
        if answer.records and self.feed is not None:
            try:
                self.feed.send(answer.records)
            except OSError as exc:
                log.error("the log writer is gone (%s): the mirror is no longer recorded", exc)
                self.feed = None
        answer.records = []
        if answer.finished and self.feed is not None:
            self.feed.close()  # the log writer sees the end of this feed
        return answer

    def idle(self) -> None:
        pass

    def abandon(self) -> None:
        if self.feed is not None:
            self.feed.close()


class LogWriter:
    """Helper: the MCAP log; it writes what the loop hands it and what arrives on `feeds` (the
    auditors' mirror records)."""

    def __init__(self, path: str, flush_every: float, feeds: tuple[Connection, ...] = ()):
        self.recorder, self.feeds = Recorder(path, flush_every), list(feeds)

    def take(self, records: list) -> None:
        """Records from a feed: (topic, schema title, JSON, ns)."""
        self.recorder.write_many([(topic, SCHEMAS[title], data, ns) for topic, title, data, ns in records])

    def handle(self, batch: list) -> Answer:
        answer, records = Answer(), []
        for item in batch:
            if item[0] == WRITE:
                records.append((item[1], SCHEMAS[item[2]], item[3], item[4]))
                continue
            self.recorder.write_many(records)
            records = []
            if item[0] == METADATA:
                self.recorder.metadata(item[1], item[2])
            elif item[0] == FINISH:
                answer.finished = True
        self.recorder.write_many(records)
        self.recorder.maybe_flush()
        if answer.finished:
            self.drain(FEED_TIMEOUT)  # the auditors have finished: their feeds end
            self.recorder.close()
        return answer

    def drain(self, timeout: float) -> None:
        """Take in the feeds until each has ended, or `timeout` seconds."""
        until = time.monotonic() + timeout
        while self.feeds and time.monotonic() < until:
            for feed in wait(self.feeds, timeout=max(0.0, until - time.monotonic())):
                self.receive(feed)
        if self.feeds:
            log.error("%d auditor feeds did not end within %g s", len(self.feeds), timeout)

    def receive(self, feed: Connection) -> None:
        try:
            self.take(feed.recv())
        except (EOFError, OSError):
            self.feeds.remove(feed)

    def idle(self) -> None:
        self.recorder.maybe_flush()

    def abandon(self) -> None:
        self.drain(2.0)  # the monitor is gone: keep what arrived, leave the log cut short
        self.recorder.flush()


class Inline:
    """In-process audit and mirror. By default every item is handled at once and its records
    returned; with `batch`, items wait for a `flush` that finds SEND_AT of them or SEND_EVERY
    seconds since the last batch (or is forced), and are handled in one batch: the monitor's loop
    without helper processes, with as few numpy calls per tick as a helper makes."""

    def __init__(self, params: dict, rids: list[str], dim: int, every: int | None, batch: bool = False):
        self.traffic, self.answers, self.batch, self.pending = RobotTraffic(params, rids, dim, every), [], batch, []
        self.counts = self.traffic.audit.to_json()
        self.sent = time.monotonic()

    def submit(self, item: tuple) -> None:
        self.pending.append(item)
        if not self.batch:
            self._handle()

    def submit_many(self, items: list) -> None:
        if not self.batch:
            for item in items:
                self.submit(item)
            return
        self.pending += items

    def _handle(self) -> None:
        if self.pending:
            batch, self.pending = self.pending, []
            self.answers.append(self.traffic.handle(batch))
            self.counts = self.answers[-1].counts

    def advance(self, tick: int) -> None:
        self.submit((ADVANCE, tick, "", b"", 0))

    def flush(self, wait: float = 0.0, force: bool = False) -> list[Answer]:
        now = time.monotonic()
        if force or len(self.pending) >= SEND_AT or now - self.sent >= SEND_EVERY:
            self.sent = now
            self._handle()
        answers, self.answers = self.answers, []
        return answers

    def close(self, timeout: float = 10.0) -> list[Answer]:
        """Close the audit: what still waits becomes unaudited."""
        self.submit((CLOSE, 0, "", b"", 0))
        return self.flush(force=True)

    def finish(self, timeout: float = 0.0) -> None:
        pass


class Local:
    """The log writer in the loop's own process: the same calls as a Worker(LogWriter, ...)."""

    cpu = 0.0  # no helper process of its own

    def __init__(self, path: str, flush_every: float):
        self.recorder = Recorder(path, flush_every)

    def write(self, records: list) -> None:
        self.recorder.write_many(records)

    def metadata(self, name: str, data: dict) -> None:
        self.recorder.metadata(name, data)

    def flush(self) -> list:
        self.recorder.maybe_flush()
        return []

    def finish(self, timeout: float = 0.0) -> None:
        self.recorder.close()
