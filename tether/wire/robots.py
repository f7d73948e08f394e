"""The per-robot messages, 2N a tick and the bulk of the traffic, with their codecs side by side:
a robot's `reading` (world → its controller) and its `command` (controller → world). Both are
encoded and decoded a tick's batch at a time: readings from and into `tether.readings.Readings`,
commands into rows. Each message is judged alone: a bad one is rejected with its reason, and the
others decode as if it had not been there."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from itertools import accumulate

import msgpack
import numpy as np

from tether import readings as values
from tether.errors import WireError
from tether.readings import Readings
from tether.wire import scan
from tether.wire.codec import INT_MAX, VERSION, Rejection, to_bytes, unpack

READING, COMMAND = "reading", "command"
_STEPS = {2: struct.Struct("<2d"), 3: struct.Struct("<3d")}
_REASON = {values.NON_FINITE: Rejection.NON_FINITE, values.NEGATIVE: Rejection.SCHEMA}


def too_many_rows(counts: np.ndarray, robots: int) -> np.ndarray:
    """Where a reading of `counts` rows is no robot's in a run of `robots` robots: a robot senses
    the others at most, `robots` - 1 rows (the one row limit the agents and the monitor apply)."""
    return np.asarray(counts) >= robots


def too_many(count: int) -> WireError:
    """The rejection of a reading `too_many_rows` refuses."""
    return WireError(Rejection.SCHEMA, f"a reading of {count} rows")


def encode_readings(tick: int, readings: Readings) -> list[bytes]:
    """Robot i's `reading` of `tick` for each reading i: a map of `tick`, `dim`, `ranges`,
    `bearings` (little-endian float64 bytes) and, for the leader alone, `goal`; the bytes of
    `msgpack.packb` on that map, written for the whole tick at once (`scan.pack_readings`)."""
    if not 0 <= tick <= INT_MAX:
        raise ValueError(f"tick {tick} out of [0, 2**63 - 1]")
    data, ends = scan.pack_readings(
        tick, readings.dim, readings.offsets, readings.ranges, readings.bearings, readings.goals, readings.leaders
    )
    whole, bounds = data.tobytes(), ends.tolist()
    return [whole[lo:hi] for lo, hi in zip(bounds, bounds[1:])]


def _joined(payloads: list[bytes]) -> tuple[bytes, np.ndarray, np.ndarray]:
    """The payloads end to end, as bytes and as uint8, with their boundaries (P + 1,)."""
    ends = np.fromiter(accumulate(map(len, payloads), initial=0), dtype=np.int64, count=len(payloads) + 1)
    whole = b"".join(payloads)
    return whole, np.frombuffer(whole, dtype=np.uint8), ends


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
    """Decode many readings of a `dim`-D run, each on its own merits: the compiled scanner reads
    those in canonical form, `_reading` all others (and gives the reason for each it rejects)."""
    _, buffer, ends = _joined(payloads)
    ticks, where = scan.scan_readings(buffer, ends, dim)
    errors: dict[int, WireError] = {}
    taken = ticks != scan.SLOW
    slow = [] if taken.all() else np.flatnonzero(~taken).tolist()
    if slow:
        extra, at = [], len(buffer)
        for i in slow:
            try:
                tick, r, b, g = _reading(payloads[i], dim)
            except WireError as exc:
                errors[i] = exc
                continue
            ticks[i] = tick
            for column, part in enumerate((r, b, g)):
                if part is not None:
                    where[i, 2 * column], where[i, 2 * column + 1] = at, len(part)
                    extra.append(part)
                    at += len(part)
        buffer = np.concatenate([buffer, np.frombuffer(b"".join(extra), dtype=np.uint8)])
        taken = ticks != scan.SLOW
    index, rows = (np.arange(len(ticks)), where) if not slow else (np.flatnonzero(taken), where[taken])
    counts = rows[:, 1] // 8
    offsets = np.zeros(len(counts) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    ranges = scan.gather(buffer, rows[:, 0], rows[:, 1]).view("<f8").astype(float, copy=False)  # (fresh arrays)
    bearings = scan.gather(buffer, rows[:, 2], rows[:, 3]).view("<f8").astype(float, copy=False)
    bearings = bearings.reshape(len(ranges), dim - 1)
    leaders = rows[:, 4] >= 0
    goal_rows = np.zeros((len(rows), dim))
    if leaders.any():
        goal_rows[leaders] = scan.gather(buffer, rows[leaders, 4], rows[leaders, 5]).view("<f8").reshape(-1, dim)
    found = values.problems(offsets, ranges, bearings, goal_rows)
    if found.count(None) != len(found):  # (a list: counted in C)
        keep = np.array([problem is None for problem in found], dtype=bool)
        for row, problem in enumerate(found):
            if problem is not None:
                errors[int(index[row])] = WireError(_REASON[problem], f"reading {problem}")
        kept_rows = np.repeat(keep, counts)
        index, counts = index[keep], counts[keep]
        offsets = np.concatenate([[0], np.cumsum(counts)])
        ranges, bearings, goal_rows, leaders = ranges[kept_rows], bearings[kept_rows], goal_rows[keep], leaders[keep]
    readings = Readings.checked(dim, offsets, ranges, bearings, goal_rows, leaders)  # (checked just above)
    return ReadingsIn(index.tolist(), ticks[index].tolist(), readings, errors)


def encode_command(tick: int, step: np.ndarray, agent: str) -> bytes:
    """A controller's `command`: the body-frame `step` answering the reading of `tick`."""
    return msgpack.packb(
        {"v": VERSION, "kind": COMMAND, "tick": tick, "dim": len(step), "step": to_bytes(step), "agent": agent},
        use_bin_type=True,
    )


def encode_commands(ticks: list[int], steps: np.ndarray, agent: str) -> list[bytes]:
    """`encode_command` for each (tick, step) row, written at once (`scan.pack_commands`)."""
    if any(not 0 <= t <= INT_MAX for t in ticks):
        raise ValueError("a tick out of [0, 2**63 - 1]")
    data, ends = scan.pack_commands(np.asarray(ticks, dtype=np.int64), steps, agent)
    whole, bounds = data.tobytes(), ends.tolist()
    return [whole[lo:hi] for lo, hi in zip(bounds, bounds[1:])]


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
    """Decode many commands of a `dim`-D run, each on its own merits (as `decode_readings`)."""
    whole, buffer, ends = _joined(payloads)
    ticks, where, same = scan.scan_commands(buffer, ends, dim)
    errors: dict[int, WireError] = {}
    steps = np.zeros((len(payloads), dim))
    chosen = ticks != scan.SLOW
    if chosen.any():
        steps[chosen] = scan.gather(buffer, where[chosen, 0], where[chosen, 1]).view("<f8").reshape(-1, dim)
    agents = [""] * len(payloads)
    name = ""  # the previous scanned message's agent, which `same` refers to
    for i, fast, repeat in zip(range(len(payloads)), chosen.tolist(), same.tolist()):
        if fast:
            name = name if repeat else whole[where[i, 2] : where[i, 2] + where[i, 3]].decode("ascii")
            agents[i] = name
            continue
        try:
            tick, step, agents[i] = _command(payloads[i], dim)
        except WireError as exc:
            errors[i] = exc
            continue
        ticks[i], steps[i] = tick, np.frombuffer(step, dtype="<f8")
    finite = np.isfinite(steps).all(axis=1)
    for i in np.flatnonzero(chosen & ~finite).tolist():
        errors[i] = WireError(Rejection.NON_FINITE, "field 'step' holds NaN or inf")
    taken = (ticks != scan.SLOW) & finite
    index = np.flatnonzero(taken)
    return CommandsIn(index.tolist(), ticks[index].tolist(), steps[index], [agents[i] for i in index.tolist()], errors)


COMMANDS = "commands"


def encode_batch(tick: int, robots: np.ndarray, steps: np.ndarray, agent: str) -> bytes:
    """An agent's `commands` of `tick`: robot `robots[m]` (its index in the run) takes the
    body-frame step `steps[m]`. One message a tick for every robot the agent answers; the world
    judges each row as it judges a robot's own `command`."""
    if not 0 <= tick <= INT_MAX:
        raise ValueError(f"tick {tick} out of [0, 2**63 - 1]")
    raw = np.ascontiguousarray(steps, dtype="<f8")
    return msgpack.packb(
        {
            "v": VERSION,
            "kind": COMMANDS,
            "tick": tick,
            "dim": int(raw.shape[1]),
            "agent": agent,
            "robots": np.ascontiguousarray(robots, dtype="<i8").tobytes(),
            "steps": raw.tobytes(),
        },
        use_bin_type=True,
    )


@dataclass(frozen=True, eq=False)
class Batch:
    """A decoded `commands` message: row m steers robot `robots[m]` with `steps[m]`, unless
    `errors` maps m to the WireError that rejects that row alone (a NaN or inf step)."""

    tick: int
    agent: str
    robots: np.ndarray
    steps: np.ndarray
    errors: dict[int, WireError]


MAX_ROWS = 1_000_000  # tether.wire.messages.MAX_ROBOTS: no run has more robots


def decode_batch(payload: bytes, dim: int) -> Batch:
    """Decode an agent's `commands` of a `dim`-D run; raises WireError for a message that is no
    such message (its rows are then not read), and rejects a row whose step is not finite."""
    data = unpack(payload, COMMANDS)
    _dim(data, dim)
    tick = _integer(data, "tick")
    agent = data.get("agent")
    if type(agent) is not str:
        raise WireError(
            Rejection.SCHEMA,
            "missing field 'agent'" if agent is None else f"field 'agent' has type {type(agent).__name__}",
        )
    robots = data.get("robots")
    if type(robots) is not bytes or len(robots) % 8:
        raise WireError(Rejection.SCHEMA, "field 'robots' is not robot indices (int64 bytes)")
    raw = _floats(data, "steps", dim)
    if len(raw) // (8 * dim) != len(robots) // 8 or len(robots) // 8 > MAX_ROWS:
        raise WireError(Rejection.SCHEMA, f"{len(raw) // (8 * dim)} steps for {len(robots) // 8} robots")
    steps = np.frombuffer(raw, "<f8").reshape(-1, dim).astype(float)
    errors = {}
    if not np.isfinite(steps).all():
        finite = np.isfinite(steps).all(axis=1)
        errors = {
            int(m): WireError(Rejection.NON_FINITE, "field 'steps' holds NaN or inf") for m in np.flatnonzero(~finite)
        }
    return Batch(tick, agent, np.frombuffer(robots, "<i8").astype(np.int64), steps, errors)
