"""The per-robot traffic, readings and commands (2N messages a tick): decoded, audited, and
mirrored (protobuf). It runs in the audit process (monitor/auditor.py) so the monitor's own loop
only routes payloads, or inline (tests). A batch is a list of items (kind, robot, key, payload,
ns); the answer lists records (topic, schema title, data, ns), violations and rejections."""

from __future__ import annotations

from dataclasses import dataclass, field

from monitor import mirror
from monitor.audit import Audit, Row
from tether.errors import WireError
from tether.params import Params
from tether.wire.batch import decode_commands, decode_readings

READING, COMMAND, ADVANCE, CLOSE, FINISH = "reading", "command", "advance", "close", "finish"
SCHEMAS = {s["title"]: s for s in (mirror.READING_SCHEMA, mirror.COMMAND_SCHEMA)}
SCHEMA_OF = {READING: mirror.READING_SCHEMA["title"], COMMAND: mirror.COMMAND_SCHEMA["title"]}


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
        self.topics: dict[str, str] = {}  # mirror topic by key, at most 2N of them (keys come off the wire)
        self.most = 2 * len(rids)

    def handle(self, batch: list) -> Answer:
        """The batch in order; its readings and its commands are each decoded, and mirrored, at once."""
        answer = Answer()
        decoded = self._readings(batch)
        decoded.update(self._commands(batch))
        for k, (kind, robot, key, _, ns) in enumerate(batch):
            if kind == ADVANCE:
                self.audit.advance(robot)
            elif kind == CLOSE:
                answer.violations += [v.to_json() for v in self.audit.settle()]
                self.audit.close()
                answer.closed = True
            elif kind in (READING, COMMAND):
                message, body = decoded[k]
                if isinstance(message, WireError):
                    if self.auditing:
                        answer.rejections.append((message.reason, message.detail, key))
                    continue
                if self.auditing:
                    (self.audit.reading if kind == READING else self.audit.command)(robot, message)
                if body is not None:
                    topic = self.topics.get(key)
                    if topic is None:
                        topic = mirror.topic(key)
                        if len(self.topics) < self.most:
                            self.topics[key] = topic
                    answer.records.append((topic, SCHEMA_OF[kind], body, ns))
        answer.violations += [v.to_json() for v in self.audit.settle()]
        answer.counts = self.audit.to_json()
        return answer

    def _mirrored(self, tick: int) -> bool:
        return bool(self.every) and tick % self.every == 0

    def _readings(self, batch: list) -> dict:
        """Position in the batch -> (Reading or the WireError rejecting it, its mirror or None)."""
        places = [k for k, item in enumerate(batch) if item[0] == READING]
        rows = decode_readings([batch[k][3] for k in places], self.dim)
        out: dict = {places[j]: (exc, None) for j, exc in rows.errors.items()}
        shown = [b for b, tick in enumerate(rows.ticks) if self._mirrored(tick)]
        bodies = dict(zip(shown, mirror.readings_proto(rows, shown)))
        out.update((places[j], (Row(rows, b, rows.ticks[b]), bodies.get(b))) for b, j in enumerate(rows.index))
        return out

    def _commands(self, batch: list) -> dict:
        places = [k for k, item in enumerate(batch) if item[0] == COMMAND]
        commands = decode_commands([batch[k][3] for k in places], self.dim)
        return {k: (c, mirror.command_proto(c) if not isinstance(c, WireError) and self._mirrored(c.tick) else None)
                for k, c in zip(places, commands)}
