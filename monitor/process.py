"""Helper processes of the monitor, and the plumbing they share. A helper is spawned (a fresh
interpreter, never a fork of the monitor's zenoh session) and is ready before the run starts.
The loop sends one batch per turn down a pipe. A thread drains the answers from a second pipe, so
neither side can block the other. `Shards` spreads robots over K helpers of one kind."""

from __future__ import annotations

import logging
import multiprocessing
import queue
import signal
import threading
import time
from multiprocessing.connection import wait

from monitor.auditor import METADATA, SEND_AT, SEND_EVERY, WRITE, Inline
from monitor.robots import ADVANCE, CLOSE, FINISH, Answer
from tether.errors import RunError

log = logging.getLogger("tether.monitor")
READY = "ready"
CONTROL = (ADVANCE, CLOSE, FINISH, WRITE, METADATA)


def serve(inbox, outbox, make, *args) -> None:
    """A helper's loop. It ignores SIGINT (a Ctrl-C reaches the whole process group): the
    monitor decides when it stops, by FINISH, or by dying (end of the pipe)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    handler = make(*args)
    outbox.send(READY)
    ready = time.process_time()
    while True:
        try:
            woken = wait([inbox, *handler.feeds], timeout=0.2)
            if not woken:
                handler.idle()
                continue
            if inbox not in woken:
                for feed in woken:
                    handler.receive(feed)
                continue
            batch = inbox.recv()
        except (EOFError, OSError):
            handler.abandon()
            return
        answer = handler.handle(batch)
        answer.cpu_seconds = time.process_time() - ready
        outbox.send(answer)
        if answer.finished:
            return


class Worker(Inline):
    """A spawned helper: `Worker(Auditor, ...)` or `Worker(LogWriter, ...)`. `lost` counts robot
    messages submitted after it died (neither audited nor recorded)."""

    batch = True  # what it is handed is answered later, batch by batch

    def __init__(self, make, *args, start_timeout: float = 120.0):
        context = multiprocessing.get_context("spawn")
        inbox, self.outbox = context.Pipe(duplex=False)
        self.inbox, outbox = context.Pipe(duplex=False)
        self.name = f"tether-{make.__name__.lower()}"
        self.process = context.Process(target=serve, args=(inbox, outbox, make, *args), name=self.name, daemon=True)
        self.process.start()
        inbox.close()
        outbox.close()
        self.batch, self.alive, self.lost, self.done, self.sent, self.cpu = [], True, 0, False, 0.0, 0.0
        self.answers: queue.SimpleQueue = queue.SimpleQueue()
        self.counts = {"violations": 0, "unaudited": 0, "audited": 0, "violators": {}}
        try:
            ready = self.inbox.poll(start_timeout) and self.inbox.recv() == READY
        except (EOFError, OSError):
            ready = False
        if not ready:
            self.process.kill()
            raise RunError(f"the monitor's {self.name} process did not start within {start_timeout:g} s "
                           f"(exit code {self.process.exitcode})")
        threading.Thread(target=self._receive, name=f"{self.name}-answers", daemon=True).start()

    def _receive(self) -> None:
        try:
            while True:
                self.answers.put(self.inbox.recv())
        except (EOFError, OSError):
            self.answers.put(None)

    def submit(self, item: tuple) -> None:
        self.batch.append(item)

    def submit_many(self, items: list) -> None:
        self.batch += items

    def write(self, records: list) -> None:
        self.batch += [(WRITE, topic, schema["title"], data, ns) for topic, schema, data, ns in records]

    def metadata(self, name: str, data: dict) -> None:
        self.batch.append((METADATA, name, data))

    def flush(self, wait: float = 0.0, force: bool = False) -> list[Answer]:
        """Send the batch so far if `force`, if it is SEND_AT items long or has waited SEND_EVERY
        seconds (fewer, larger pipe writes); return the answers that have arrived (waiting up to
        `wait` s)."""
        now = time.monotonic()
        if self.batch and (force or len(self.batch) >= SEND_AT or now - self.sent >= SEND_EVERY):
            self.sent = now
            if self.alive:
                try:
                    self.outbox.send(self.batch)
                except OSError as exc:
                    log.error("the monitor's %s process failed (%s)", self.name, exc)
                    self.alive = False
            if not self.alive:
                self.lost += sum(item[0] not in CONTROL for item in self.batch)
            self.batch = []
        answers = []
        try:
            while True:
                answer = self.answers.get(timeout=wait) if wait else self.answers.get_nowait()
                if answer is None:
                    self.done = True
                    break
                answers.append(answer)
                self.cpu = answer.cpu_seconds
                if answer.counts:
                    self.counts = answer.counts
                wait = 0.0
        except queue.Empty:
            pass
        return answers

    def _until(self, test, timeout: float) -> list[Answer]:
        answers, until = self.flush(force=True), time.monotonic() + timeout
        while self.alive and not self.done and not any(test(a) for a in answers) and time.monotonic() < until:
            answers += self.flush(wait=0.1, force=True)
        return answers

    def close(self, timeout: float = 60.0) -> list[Answer]:
        """Close the audit (what still waits becomes unaudited); the answers up to its last."""
        self.submit((CLOSE, 0, "", b"", 0))
        return self._until(lambda a: a.closed, timeout)

    def finish(self, timeout: float = 60.0) -> None:
        """Let the helper finish (the log writer closes the log) and go."""
        self.submit((FINISH, 0, "", b"", 0))
        self._until(lambda a: a.finished, timeout)
        self.process.join(timeout)
        if self.process.is_alive():
            self.process.kill()
        self.outbox.close()


class Shards:
    """K auditors, robot r audited by shard r % K; the same interface as one Worker."""

    batch = True

    def __init__(self, workers: list[Worker]):
        self.workers = workers
        self.counts = {"violations": 0, "unaudited": 0, "audited": 0, "violators": {}}

    @property
    def lost(self) -> int:
        return sum(w.lost for w in self.workers)

    def submit(self, item: tuple) -> None:
        self.workers[item[1] % len(self.workers)].submit(item)

    def submit_many(self, items: list) -> None:
        if len(self.workers) == 1:
            return self.workers[0].submit_many(items)
        for item in items:
            self.submit(item)

    def advance(self, tick: int) -> None:
        for w in self.workers:
            w.advance(tick)

    def _merged(self, answers: list[Answer]) -> list[Answer]:
        violators: dict = {}
        for w in self.workers:
            violators.update(w.counts.get("violators", {}))
        self.counts = {k: sum(w.counts.get(k, 0) for w in self.workers) for k in ("violations", "unaudited", "audited")}
        self.counts["violators"] = dict(sorted(violators.items(), key=lambda kv: -kv[1])[:100])
        return answers

    def flush(self, wait: float = 0.0, force: bool = False) -> list[Answer]:
        return self._merged([a for w in self.workers for a in w.flush(wait, force)])

    def close(self, timeout: float = 60.0) -> list[Answer]:
        for w in self.workers:
            w.submit((CLOSE, 0, "", b"", 0))
        return self._merged([a for w in self.workers for a in w._until(lambda a: a.closed, timeout)])

    def finish(self, timeout: float = 60.0) -> None:
        for w in self.workers:
            w.finish(timeout)
