"""The per-robot messages, 2N a tick and the bulk of the traffic, with their codecs side by side:
a robot's `reading` (world → its controller) and its `command` (controller → world). Both are
encoded and decoded a tick's batch at a time: readings from and into `tether.readings.Readings`,
commands into rows. Each message is judged alone: a bad one is rejected with its reason, and the
others decode as if it had not been there."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import msgpack
import numpy as np

from tether import readings as values
from tether.errors import WireError
from tether.readings import Readings
from tether.wire.codec import INT_MAX, VERSION, Rejection, to_bytes, unpack

READING, COMMAND = "reading", "command"
_STEPS = {2: struct.Struct("<2d"), 3: struct.Struct("<3d")}
_REASON = {values.NON_FINITE: Rejection.NON_FINITE, values.NEGATIVE: Rejection.SCHEMA}


def encode_readings(tick: int, readings: Readings) -> list[bytes]:
    """Robot i's `reading` of `tick` for each reading i: a map of `tick`, `dim`, `ranges`,
    `bearings` (little-endian float64 bytes) and, for the leader alone, `goal`."""
    dim = readings.dim
    flat_r, flat_b, width = to_bytes(readings.ranges), to_bytes(readings.bearings), 8 * (dim - 1)
    head = {"v": VERSION, "kind": READING, "tick": tick, "dim": dim}
    bounds, leaders = readings.offsets.tolist(), readings.leaders.tolist()
    out = []
    for robot in range(len(readings)):
        lo, hi = bounds[robot], bounds[robot + 1]
        body = {**head, "ranges": flat_r[8 * lo : 8 * hi], "bearings": flat_b[width * lo : width * hi]}
        if leaders[robot]:
            body["goal"] = to_bytes(readings.goals[robot])
        out.append(msgpack.packb(body, use_bin_type=True))
    return out


def _integer(data: dict, name: str, low: int = 0) -> int:
    value = data.get(name)
    if type(value) is not int:
        raise WireError(
            Rejection.SCHEMA,
            f"missing field '{name}'" if value is None else f"field '{name}' has type {type(value).__name__}",
        )
    if not low <= value <= INT_MAX:
        raise WireError(Rejection.SCHEMA, f"field '{name}' must be in [{low}, 2**63 - 1], got {value}")
    return value


def _dim(data: dict, run_dim: int) -> int:
    dim = _integer(data, "dim")
    if dim not in (2, 3):
        raise WireError(Rejection.SCHEMA, f"dim must be 2 or 3, got {dim}")
    if dim != run_dim:
        raise WireError(Rejection.SCHEMA, f"a {dim}D message in a {run_dim}D run")
    return dim


def _floats(data: dict, name: str, width: int) -> bytes:
    raw = data.get(name)
    if type(raw) is not bytes:
        raise WireError(
            Rejection.SCHEMA,
            f"missing field '{name}'" if raw is None else f"field '{name}' has type {type(raw).__name__}",
        )
    if len(raw) % (8 * width):
        raise WireError(Rejection.SCHEMA, f"field '{name}' has {len(raw)} bytes, not a multiple of {8 * width}")
    return raw


def _reading(payload: bytes, dim: int) -> tuple[int, bytes, bytes, bytes | None]:
    """(tick, ranges, bearings, goal or None) of one reading, structure checked; raises WireError."""
    data = unpack(payload, READING)
    _dim(data, dim)
    ranges = _floats(data, "ranges", 1)
    bearings = _floats(data, "bearings", dim - 1)
    if len(bearings) != len(ranges) * (dim - 1):
        raise WireError(Rejection.SCHEMA, f"{len(bearings) // 8} bearings for {len(ranges) // 8} ranges in {dim}D")
    goal = data.get("goal")
    if goal is not None and len(_floats(data, "goal", dim)) != 8 * dim:
        raise WireError(Rejection.SCHEMA, f"field 'goal' must hold {dim} numbers")
    return _integer(data, "tick"), ranges, bearings, goal


@dataclass(frozen=True, eq=False)
class ReadingsIn:
    """Decoded readings: input item `index[b]`, the reading of tick `ticks[b]`, is reading b of
    `readings`; `errors` maps every other input position to the WireError that rejects it."""

    index: list[int]
    ticks: list[int]
    readings: Readings
    errors: dict[int, WireError]


def decode_readings(payloads: list[bytes], dim: int) -> ReadingsIn:
    """Decode many readings of a `dim`-D run, each on its own merits."""
    index, ticks, pieces_r, pieces_b, goals, errors = [], [], [], [], [], {}
    for i, payload in enumerate(payloads):
        try:
            tick, r, b, g = _reading(payload, dim)
        except WireError as exc:
            errors[i] = exc
            continue
        index.append(i)
        ticks.append(tick)
        pieces_r.append(r)
        pieces_b.append(b)
        goals.append(g)
    counts = np.fromiter((len(p) // 8 for p in pieces_r), dtype=np.int64, count=len(pieces_r))
    offsets = np.zeros(len(counts) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    ranges = np.frombuffer(b"".join(pieces_r), dtype="<f8").astype(float)
    bearings = np.frombuffer(b"".join(pieces_b), dtype="<f8").astype(float).reshape(len(ranges), dim - 1)
    leaders = np.array([g is not None for g in goals], dtype=bool)
    goal_rows = np.zeros((len(goals), dim))
    for row, goal in enumerate(goals):
        if goal is not None:
            goal_rows[row] = np.frombuffer(goal, dtype="<f8")
    found = values.problems(offsets, ranges, bearings, goal_rows)
    keep = np.array([problem is None for problem in found], dtype=bool)
    for row, problem in enumerate(found):
        if problem is not None:
            errors[index[row]] = WireError(_REASON[problem], f"reading {problem}")
    if not keep.all():
        chosen, rows = keep.tolist(), np.repeat(keep, np.diff(offsets))
        index, ticks = [i for i, k in zip(index, chosen) if k], [t for t, k in zip(ticks, chosen) if k]
        offsets = np.concatenate([[0], np.cumsum(np.diff(offsets)[keep])])
        ranges, bearings, goal_rows, leaders = ranges[rows], bearings[rows], goal_rows[keep], leaders[keep]
    return ReadingsIn(index, ticks, Readings(dim, offsets, ranges, bearings, goal_rows, leaders), errors)


def encode_command(tick: int, step: np.ndarray, agent: str) -> bytes:
    """A controller's `command`: the body-frame `step` answering the reading of `tick`."""
    return msgpack.packb(
        {"v": VERSION, "kind": COMMAND, "tick": tick, "dim": len(step), "step": to_bytes(step), "agent": agent},
        use_bin_type=True,
    )


def _command(payload: bytes, dim: int) -> tuple[int, bytes, str]:
    """(tick, step bytes, agent) of one command, structure and values checked; raises WireError."""
    data = unpack(payload, COMMAND)
    _dim(data, dim)
    tick = _integer(data, "tick")
    step = _floats(data, "step", dim)
    if len(step) != 8 * dim:
        raise WireError(Rejection.SCHEMA, f"field 'step' must hold {dim} numbers, got {len(step) // 8}")
    agent = data.get("agent")
    if type(agent) is not str:
        raise WireError(
            Rejection.SCHEMA,
            "missing field 'agent'" if agent is None else f"field 'agent' has type {type(agent).__name__}",
        )
    if not all(map(math.isfinite, _STEPS[dim].unpack(step))):
        raise WireError(Rejection.NON_FINITE, "field 'step' holds NaN or inf")
    return tick, step, agent


@dataclass(frozen=True, eq=False)
class CommandsIn:
    """Decoded commands: input item `index[b]` answers tick `ticks[b]` with `steps[b]` (B, dim)
    from `agents[b]`; `errors` maps every other input position to the WireError that rejects it."""

    index: list[int]
    ticks: list[int]
    steps: np.ndarray
    agents: list[str]
    errors: dict[int, WireError]


def decode_commands(payloads: list[bytes], dim: int) -> CommandsIn:
    """Decode many commands of a `dim`-D run, each on its own merits."""
    index, ticks, pieces, agents, errors = [], [], [], [], {}
    for i, payload in enumerate(payloads):
        try:
            tick, step, agent = _command(payload, dim)
        except WireError as exc:
            errors[i] = exc
            continue
        index.append(i)
        ticks.append(tick)
        pieces.append(step)
        agents.append(agent)
    steps = np.frombuffer(b"".join(pieces), dtype="<f8").astype(float).reshape(len(pieces), dim)
    return CommandsIn(index, ticks, steps, agents, errors)
