"""The per-robot traffic, readings and commands (2N messages a tick): decoded, audited, and
mirrored as JSON. It runs in the audit process (monitor/auditor.py) so the monitor's own loop
only routes payloads, or inline (tests). A batch is a list of items (kind, robot, key, payload,
ns); the answer lists records (topic, schema title, JSON, ns), violations and rejections."""

from __future__ import annotations

from dataclasses import dataclass, field

from monitor import mirror
from monitor.audit import Audit
from tether.errors import WireError
from tether.params import Params
from tether.wire import Command, Reading
from tether.wire.batch import decode_readings

READING, COMMAND, ADVANCE, CLOSE, FINISH = "reading", "command", "advance", "close", "finish"
SCHEMAS = {s["title"]: s for s in (mirror.READING_SCHEMA, mirror.COMMAND_SCHEMA)}


@dataclass
class Answer:
    records: list = field(default_factory=list)
    violations: list = field(default_factory=list)
    rejections: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)
    closed: bool = False  # the audit has closed (the answer to CLOSE)
    finished: bool = False  # the worker is leaving (the answer to FINISH)
    cpu_seconds: float = 0.0  # the helper process's CPU time since it was ready


class RobotTraffic:
    def __init__(self, params: dict, rids: list[str], dim: int, mirror_every: int | None, audit: bool = True):
        """`mirror_every`: mirror the messages of every n-th tick (None: no mirror); `audit`: audit
        them and report rejections (a mirror-only instance leaves both to another)."""
        self.audit = Audit(Params.from_dict(params), rids)
        self.dim, self.every, self.auditing = dim, mirror_every, audit

    def handle(self, batch: list) -> Answer:
        answer = Answer()
        places = [k for k, item in enumerate(batch) if item[0] == READING]
        rows = decode_readings([batch[k][3] for k in places], self.dim)  # all readings at once
        readings: dict[int, Reading | WireError] = {places[j]: exc for j, exc in rows.errors.items()}
        readings.update((places[j], rows.reading(b)) for b, j in enumerate(rows.index))
        for k, (kind, robot, key, payload, ns) in enumerate(batch):
            if kind == ADVANCE:
                self.audit.advance(robot)
            elif kind == CLOSE:
                answer.violations += [v.to_json() for v in self.audit.settle()]
                self.audit.close()
                answer.closed = True
            else:
                try:
                    self.one(kind, robot, key, readings.get(k, payload), ns, answer.records)
                except WireError as exc:
                    if self.auditing:
                        answer.rejections.append((exc.reason, exc.detail, key))
        answer.violations += [v.to_json() for v in self.audit.settle()]
        answer.counts = self.audit.to_json()
        return answer

    def one(self, kind: str, robot: int, key: str, payload, ns: int, records: list) -> None:
        """One message: a reading comes decoded (a Reading, or the WireError that rejects it)."""
        if kind == READING:
            if isinstance(payload, WireError):
                raise payload
            message = payload
            if self.auditing:
                self.audit.reading(robot, message)
            body, schema = (mirror.reading_json, mirror.READING_SCHEMA) if self.every else (None, None)
        else:
            message = Command.decode(payload)
            if self.auditing:
                self.audit.command(robot, message)
            body, schema = (mirror.command_json, mirror.COMMAND_SCHEMA) if self.every else (None, None)
        if body is not None and message.tick % self.every == 0:
            records.append((mirror.topic(key), schema["title"], body(message), ns))
