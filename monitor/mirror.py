"""The bus mirror: every bus message again, under a topic that mirrors its key
(`tether/<run>/robot/r007/reading` -> `/robot/r007/reading`), with a schema per kind. The
per-robot messages (2N a tick) are protobuf, whose packed `repeated double` fields are the
wire's own float64 bytes: exact values, no number formatting. The others are JSON. Arrays are
flat (`bearings` row-major as on the wire); `goal` is empty for every robot but the leader."""

from __future__ import annotations

import json
import math

import numpy as np

from monitor import proto
from monitor.proto import DOUBLE, STRING, UINT32, UINT64, Field
from tether.wire import AgentStats, Command, Reading, Status
from tether.wire.batch import Rows
from tether.wire.codec import to_bytes

COUNT = {"type": "integer", "minimum": 0}
COUNTS = {"type": "object", "properties": {}, "additionalProperties": COUNT,
          "description": "count per rejection reason"}
CACHED = 4096  # agent ids kept


def topic(key: str) -> str:
    """Mirror topic of a bus key: the key without its `tether/<run>` prefix."""
    return "/" + key.split("/", 2)[2]


def _schema(title: str, description: str, properties: dict) -> dict:
    return {"title": title, "description": description, "type": "object", "properties": properties,
            "required": list(properties)}


READING_SCHEMA = proto.schema("tether", "Reading", "One robot's sensor reading of `tick`, in its body frame, "
                              "shuffled, without identities.", [
                                  Field("tick", 1, UINT64), Field("dim", 2, UINT32),
                                  Field("ranges", 3, DOUBLE, repeated=True),  # measured ranges r̂ (M)
                                  Field("bearings", 4, DOUBLE, repeated=True),  # M·(dim−1) radians: 2D θ; 3D φ, θ per row
                                  Field("goal", 5, DOUBLE, repeated=True)])  # unit goal direction (leader only)
COMMAND_SCHEMA = proto.schema("tether", "Command", "A controller's answer to the reading of `tick`.", [
    Field("tick", 1, UINT64), Field("step", 2, DOUBLE, repeated=True),  # displacement in the robot's body frame
    Field("length", 3, DOUBLE), Field("agent", 4, STRING)])  # |step|, and the agent that sent it
STATUS_SCHEMA = _schema("tether.WorldStatus", "The world's phase and totals.", {
    "phase": {"type": "string", "enum": ["waiting", "running", "done", "aborted"]}, "tick": COUNT, "ticks": COUNT,
    "live": COUNT, "held_steps": COUNT, "rejected": COUNTS, "reason": {"type": "string"},
    "seconds": {"type": "number"}})
STATS_SCHEMA = _schema("tether.AgentStats", "An agent's totals, sent when it leaves or the run ends.", {
    "agent": {"type": "string"}, "robots": {"type": "array", "items": {"type": "string"}}, "readings": COUNT,
    "commands": COUNT, "rejected": COUNTS})


_TICK, _DIM, _RANGES, _BEARINGS, _GOAL = (proto.key(number, wire) for number, wire in (
    (1, proto.VARINT), (2, proto.VARINT), (3, proto.LEN), (4, proto.LEN), (5, proto.LEN)))  # tether.Reading's
_STEP, _LENGTH, _AGENT = proto.key(2, proto.LEN), proto.key(3, proto.I64), proto.key(4, proto.LEN)  # tether.Command's


def _reading(tick: int, dim: int, ranges: bytes, bearings: bytes, goal: bytes) -> bytes:
    return b"".join((proto.uint(_TICK, tick), proto.uint(_DIM, dim), proto.packed(_RANGES, ranges),
                     proto.packed(_BEARINGS, bearings), proto.packed(_GOAL, goal)))


def reading_proto(reading: Reading) -> bytes:
    """The mirror of a decoded reading: a tether.Reading message."""
    goal = b"" if reading.goal is None else to_bytes(reading.goal)
    return _reading(reading.tick, reading.dim, to_bytes(reading.ranges), to_bytes(reading.bearings), goal)


def readings_proto(rows: Rows, which: list[int]) -> list[bytes]:
    """`reading_proto` of rows `which` of a decoded batch, byte for byte, cut out of the batch's
    float64 bytes (each row's bearings are dim − 1 numbers)."""
    ranges, bearings, width = to_bytes(rows.ranges), to_bytes(rows.bearings), 8 * (rows.dim - 1)
    offsets, leaders = rows.offsets.tolist(), rows.leaders.tolist()
    return [_reading(rows.ticks[b], rows.dim, ranges[8 * offsets[b]:8 * offsets[b + 1]],
                     bearings[width * offsets[b]:width * offsets[b + 1]], to_bytes(rows.goals[b]) if leaders[b] else b"")
            for b in which]


_AGENTS: dict[str, bytes] = {}


def command_proto(command: Command) -> bytes:
    """The mirror of a decoded (so finite) command: a tether.Command message."""
    agent = _AGENTS.get(command.agent)
    if agent is None:
        agent = proto.string(_AGENT, command.agent)
        if len(_AGENTS) < CACHED:  # ids come off the wire: the cache stays bounded
            _AGENTS[command.agent] = agent
    return b"".join((proto.uint(_TICK, command.tick), proto.packed(_STEP, to_bytes(command.step)),
                     proto.double(_LENGTH, math.hypot(*command.step.tolist())), agent))


def status_json(status: Status) -> dict:
    return {"phase": status.phase, "tick": status.tick, "ticks": status.ticks, "live": status.live,
            "held_steps": status.held_steps, "rejected": dict(status.rejected), "reason": status.reason,
            "seconds": status.seconds}


def stats_json(stats: AgentStats) -> dict:
    return {"agent": stats.agent, "robots": [str(r) for r in stats.robots], "readings": stats.readings,
            "commands": stats.commands, "rejected": dict(stats.rejected)}
