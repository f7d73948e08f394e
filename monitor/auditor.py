"""The audit in a process of its own, so recording never waits for the bounds: the monitor hands
it the raw payloads of the readings and commands it accepted, in one batch per loop turn, and
picks up the violations and running counts when they are ready. The process is spawned (a fresh
interpreter, never a fork of the monitor's zenoh session)."""

from __future__ import annotations

import logging
import multiprocessing
import time

from monitor.audit import Audit, Violation
from tether.params import Params
from tether.wire import Command, Reading

log = logging.getLogger("tether.monitor")

READING, COMMAND, ADVANCE, CLOSE = "r", "c", "a", "x"


def serve(conn, params: dict, rids: list[str]) -> None:
    """The worker: audit every batch, answer with (counts, violations of the batch)."""
    audit = Audit(Params.from_dict(params), rids)
    while True:
        try:
            batch = conn.recv()
        except (EOFError, OSError, KeyboardInterrupt):
            return
        found, closing = [], False
        for kind, value, payload in batch:
            if kind == READING:
                found.append(audit.reading(value, Reading.decode(payload)))
            elif kind == COMMAND:
                found.append(audit.command(value, Command.decode(payload)))
            elif kind == ADVANCE:
                audit.advance(value)
            else:
                audit.close()
                closing = True
        conn.send((audit.to_json(), [v.to_json() for v in found if v is not None]))
        if closing:
            return


class AuditProcess:
    """The monitor's end: the same counts as Audit, some milliseconds behind."""

    def __init__(self, params: dict, rids: list[str]):
        context = multiprocessing.get_context("spawn")
        self.conn, child = context.Pipe()
        self.process = context.Process(target=serve, args=(child, params, rids), name="tether-audit", daemon=True)
        self.process.start()
        child.close()
        self.rids, self.batch, self.alive = rids, [], True
        self.counts = {"violations": 0, "unaudited": 0, "audited": 0, "violators": {}}
        self.lost = 0

    def reading(self, robot: int, payload: bytes) -> None:
        self.batch.append((READING, robot, payload))

    def command(self, robot: int, payload: bytes) -> None:
        self.batch.append((COMMAND, robot, payload))

    def advance(self, tick: int) -> None:
        self.batch.append((ADVANCE, tick, None))

    def send(self) -> None:
        if not self.batch:
            return
        if self.alive:
            try:
                self.conn.send(self.batch)
            except OSError as exc:
                self._died(exc)
        if not self.alive:
            self.lost += sum(kind in (READING, COMMAND) for kind, _, _ in self.batch)
        self.batch = []

    def results(self, wait: float = 0.0) -> list[Violation]:
        """Violations found since the last call (waiting up to `wait` s for the first answer)."""
        found = []
        try:
            while self.alive and self.conn.poll(wait):
                counts, violations = self.conn.recv()
                self.counts = counts
                found += [Violation.from_json(v) for v in violations]
                wait = 0.0
        except (EOFError, OSError) as exc:
            self._died(exc)
        return found

    def _died(self, exc: Exception) -> None:
        log.error("the audit process died (%s): steps from now on stay unaudited", exc)
        self.alive = False

    def close(self, timeout: float = 10.0) -> list[Violation]:
        """Finish the audit (what still waits is unaudited); returns the last violations."""
        self.batch.append((CLOSE, 0, None))
        self.send()
        found, until = [], time.monotonic() + timeout
        try:
            while self.alive and time.monotonic() < until:
                if self.conn.poll(0.05):
                    counts, violations = self.conn.recv()
                    self.counts = counts
                    found += [Violation.from_json(v) for v in violations]
                elif not self.process.is_alive():
                    break
        except (EOFError, OSError):
            pass  # the worker answered its last batch and left
        self.process.join(timeout)
        if self.process.is_alive():
            self.process.kill()
        self.conn.close()
        return found

    @property
    def violations(self) -> int:
        return self.counts["violations"]

    @property
    def unaudited(self) -> int:
        return self.counts["unaudited"] + self.lost

    def to_json(self) -> dict:
        return {**self.counts, "unaudited": self.unaudited}

