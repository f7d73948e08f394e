"""The bus mirror: every bus message again as JSON, under a topic that mirrors its key
(`tether/<run>/robot/r007/reading` -> `/robot/r007/reading`), with a JSON schema per kind.
Arrays are flat lists of numbers (Foxglove types no nested arrays): `bearings` row-major as on
the wire, `goal` empty for every robot but the leader. The per-robot messages (2N a tick) are
written from templates with DIGITS significant digits per number, three times faster than
`json.dumps`; the audit works on the exact wire values."""

from __future__ import annotations

import json
import math

import numpy as np

from tether.wire import AgentStats, Command, Reading, Status
from tether.wire.batch import Rows

COUNT = {"type": "integer", "minimum": 0}
NUMBERS = {"type": "array", "items": {"type": "number"}}
COUNTS = {"type": "object", "properties": {}, "additionalProperties": COUNT,
          "description": "count per rejection reason"}


DIGITS = 9
CACHED = 4096  # templates (and agent ids) kept per kind
_LISTS: dict[int, str] = {}


def _list(length: int) -> str:
    return "[" + ",".join([f"%.{DIGITS}g"] * length) + "]"


def numbers(values) -> str:
    """A JSON list of finite floats with DIGITS significant digits (one %-format per length)."""
    values = np.asarray(values, dtype=float).ravel().tolist()
    template = _LISTS.get(len(values))
    if template is None:
        template = _list(len(values))
        if len(_LISTS) < CACHED:  # sizes come off the wire: the cache stays bounded
            _LISTS[len(values)] = template
    return template % tuple(values)


def topic(key: str) -> str:
    """Mirror topic of a bus key: the key without its `tether/<run>` prefix."""
    return "/" + key.split("/", 2)[2]


def _schema(title: str, description: str, properties: dict) -> dict:
    return {"title": title, "description": description, "type": "object", "properties": properties,
            "required": list(properties)}


READING_SCHEMA = _schema("tether.Reading", "One robot's sensor reading of `tick`, in its body frame, shuffled, "
                         "without identities.", {
                             "tick": COUNT, "dim": {"type": "integer", "minimum": 2, "maximum": 3},
                             "ranges": {**NUMBERS, "description": "measured ranges r̂ (M)"},
                             "bearings": {**NUMBERS, "description": "M·(dim−1) radians: 2D θ; 3D φ then θ per row"},
                             "goal": {**NUMBERS, "description": "unit goal direction (leader only; empty otherwise)"}})
COMMAND_SCHEMA = _schema("tether.Command", "A controller's answer to the reading of `tick`.", {
    "tick": COUNT, "step": {**NUMBERS, "description": "displacement in the robot's body frame"},
    "length": {"type": "number", "description": "|step|"}, "agent": {"type": "string"}})
STATUS_SCHEMA = _schema("tether.WorldStatus", "The world's phase and totals.", {
    "phase": {"type": "string", "enum": ["waiting", "running", "done", "aborted"]}, "tick": COUNT, "ticks": COUNT,
    "live": COUNT, "held_steps": COUNT, "rejected": COUNTS, "reason": {"type": "string"},
    "seconds": {"type": "number"}})
STATS_SCHEMA = _schema("tether.AgentStats", "An agent's totals, sent when it leaves or the run ends.", {
    "agent": {"type": "string"}, "robots": {"type": "array", "items": {"type": "string"}}, "readings": COUNT,
    "commands": COUNT, "rejected": COUNTS})


def reading_json(reading: Reading) -> bytes:
    """The mirror of a decoded (so finite) reading."""
    goal = "[]" if reading.goal is None else numbers(reading.goal)
    return ('{"tick":%d,"dim":%d,"ranges":%s,"bearings":%s,"goal":%s}' % (
        reading.tick, reading.dim, numbers(reading.ranges), numbers(reading.bearings), goal)).encode()


_READINGS: dict[tuple[int, int, int], str] = {}


def readings_json(rows: Rows, which: list[int]) -> list[bytes]:
    """`reading_json` of rows `which` of a decoded batch, byte for byte, with one format per reading
    (a template per neighbour count) over the batch's numbers taken out of numpy once."""
    ranges, bearings, width = rows.ranges.tolist(), rows.bearings.ravel().tolist(), rows.dim - 1
    offsets, leaders = rows.offsets.tolist(), rows.leaders.tolist()
    out = []
    for b in which:
        lo, hi = offsets[b], offsets[b + 1]
        goal = rows.goals[b].tolist() if leaders[b] else []
        shape = (rows.dim, hi - lo, len(goal))
        template = _READINGS.get(shape)
        if template is None:
            template = ('{"tick":%%d,"dim":%d,"ranges":%s,"bearings":%s,"goal":%s}' % (
                rows.dim, _list(hi - lo), _list((hi - lo) * width), _list(len(goal))))
            if len(_READINGS) < CACHED:  # sizes come off the wire: the cache stays bounded
                _READINGS[shape] = template
        out.append((template % (rows.ticks[b], *ranges[lo:hi], *bearings[lo * width:hi * width], *goal)).encode())
    return out


_COMMANDS = {dim: '{"tick":%%d,"step":%s,"length":%%.%dg,"agent":%%s}' % (_list(dim), DIGITS) for dim in (2, 3)}
_AGENTS: dict[str, str] = {}


def command_json(command: Command) -> bytes:
    """The mirror of a decoded (so finite) command; agent ids are key chunks, so plain text."""
    step = command.step.tolist()
    length = math.sqrt(sum(v * v for v in step))
    agent = _AGENTS.get(command.agent)
    if agent is None:
        agent = json.dumps(command.agent)
        if len(_AGENTS) < CACHED:  # ids come off the wire: the cache stays bounded
            _AGENTS[command.agent] = agent
    return (_COMMANDS[len(step)] % (command.tick, *step, length, agent)).encode()


def status_json(status: Status) -> dict:
    return {"phase": status.phase, "tick": status.tick, "ticks": status.ticks, "live": status.live,
            "held_steps": status.held_steps, "rejected": dict(status.rejected), "reason": status.reason,
            "seconds": status.seconds}


def stats_json(stats: AgentStats) -> dict:
    return {"agent": stats.agent, "robots": [str(r) for r in stats.robots], "readings": stats.readings,
            "commands": stats.commands, "rejected": dict(stats.rejected)}
