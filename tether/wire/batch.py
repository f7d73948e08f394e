"""Batched codecs for the per-robot messages of a tick (2N of them, the bulk of the traffic): one
tick's readings encoded from the world's flat observation; many readings decoded into the flat
rows that batched steering and the audit take, and many commands decoded, with one numpy pass for
the whole batch instead of a few per message. A message the fast path does not take, or whose
numbers fail a check, is decoded by `Reading.decode` or `Command.decode` alone, so every
rejection is exactly the one that message would get by itself, and every accepted value is the
same float64."""

from __future__ import annotations

import math
from dataclasses import dataclass

import msgpack
import numpy as np

from tether.errors import WireError
from tether.wire.codec import VERSION, Rejection, to_bytes
from tether.wire.messages import Command, Reading


def encode_readings(tick: int, dim: int, offsets: np.ndarray, ranges: np.ndarray, bearings: np.ndarray,
                    goal: np.ndarray | None = None, leader: int | None = None) -> list[bytes]:
    """Robot i's reading of `tick` for every i, byte for byte `Reading.encode`: rows
    offsets[i]:offsets[i+1] of ranges (T,) and bearings (T, dim-1); `goal` for the `leader` alone."""
    flat_r, flat_b, width = to_bytes(ranges), to_bytes(bearings), 8 * (dim - 1)
    head = {"v": VERSION, "kind": "reading", "tick": tick, "dim": dim}
    bounds = np.asarray(offsets).tolist()
    out = []
    for robot in range(len(bounds) - 1):
        lo, hi = bounds[robot], bounds[robot + 1]
        body = {**head, "ranges": flat_r[8 * lo:8 * hi], "bearings": flat_b[width * lo:width * hi]}
        if robot == leader and goal is not None:
            body["goal"] = to_bytes(goal)
        out.append(msgpack.packb(body, use_bin_type=True))
    return out


@dataclass(frozen=True, eq=False)
class Rows:
    """Decoded readings laid end to end: row b is input item index[b], read at ticks[b], with
    neighbour rows offsets[b]:offsets[b+1] of ranges (T,) and bearings (T, dim-1), and the goal
    goals[b] if leaders[b]. `errors` maps the other input positions to their WireError."""

    dim: int
    index: list
    ticks: list
    offsets: np.ndarray
    ranges: np.ndarray
    bearings: np.ndarray
    goals: np.ndarray
    leaders: np.ndarray
    errors: dict

    @property
    def counts(self) -> np.ndarray:
        return np.diff(self.offsets)

    def reading(self, b: int) -> Reading:
        lo, hi = int(self.offsets[b]), int(self.offsets[b + 1])
        goal = self.goals[b] if self.leaders[b] else None
        return Reading(self.ticks[b], self.dim, self.ranges[lo:hi], self.bearings[lo:hi], goal)

    def select(self, keep: np.ndarray) -> "Rows":
        """The rows where `keep` (B,) is true (the others' errors are the caller's to record)."""
        counts = self.counts[keep]
        offsets = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        rows = np.repeat(keep, self.counts)
        return Rows(self.dim, [i for i, k in zip(self.index, keep.tolist()) if k],
                    [t for t, k in zip(self.ticks, keep.tolist()) if k], offsets, self.ranges[rows],
                    self.bearings[rows], self.goals[keep], self.leaders[keep], self.errors)


def _head(payload: bytes, kind: str, dim: int) -> dict | None:
    """The map of a message of `kind` with a valid tick and this run's `dim`, or None for anything
    else (which the message's own decode then judges)."""
    try:
        data = msgpack.unpackb(payload, raw=False, strict_map_key=True)
    except Exception:
        return None
    if type(data) is not dict or data.get("v") != VERSION or data.get("kind") != kind:
        return None
    tick, d = data.get("tick"), data.get("dim")
    if type(tick) is not int or tick < 0 or type(d) is not int or d != dim:
        return None
    return data


def _fast(payload: bytes, dim: int):
    """(tick, ranges bytes, bearings bytes, goal bytes or None) of a well-formed reading of `dim`,
    or None for anything else (which Reading.decode then judges)."""
    data = _head(payload, "reading", dim)
    if data is None:
        return None
    r, b, g = data.get("ranges"), data.get("bearings"), data.get("goal")
    if type(r) is not bytes or type(b) is not bytes or len(r) % 8 or len(b) != len(r) * (dim - 1):
        return None
    if g is not None and (type(g) is not bytes or len(g) != 8 * dim):
        return None
    return data["tick"], r, b, g


def decode_readings(payloads: list[bytes], dim: int) -> Rows:
    """Decode many readings of a `dim`-D run; each item is a Rows row or an entry of Rows.errors."""
    index, ticks, pieces_r, pieces_b, goals, errors = [], [], [], [], [], {}
    for i, payload in enumerate(payloads):
        fast = _fast(payload, dim)
        if fast is None:
            try:
                reading = Reading.decode(payload)
            except WireError as exc:
                errors[i] = exc
                continue
            if reading.dim != dim:
                errors[i] = WireError(Rejection.SCHEMA, f"reading is {reading.dim}D in a {dim}D run")
                continue
            goal = None if reading.goal is None else to_bytes(reading.goal)
            fast = reading.tick, to_bytes(reading.ranges), to_bytes(reading.bearings), goal
        index.append(i)
        ticks.append(fast[0])
        pieces_r.append(fast[1])
        pieces_b.append(fast[2])
        goals.append(fast[3])
    counts = np.fromiter((len(p) // 8 for p in pieces_r), dtype=np.int64, count=len(pieces_r))
    offsets = np.zeros(len(counts) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    ranges = np.frombuffer(b"".join(pieces_r), dtype="<f8")
    bearings = np.frombuffer(b"".join(pieces_b), dtype="<f8").reshape(len(ranges), dim - 1)
    leaders = np.array([g is not None for g in goals], dtype=bool)
    goal_rows = np.zeros((len(goals), dim))
    for b in np.flatnonzero(leaders).tolist():
        goal_rows[b] = np.frombuffer(goals[b], dtype="<f8")
    rows = Rows(dim, index, ticks, offsets, ranges, bearings, goal_rows, leaders, errors)
    bad = _flagged(rows)
    if not bad.any():
        return rows
    for b in np.flatnonzero(bad).tolist():  # Reading.decode names the problem (and must find one)
        try:
            Reading.decode(payloads[index[b]])
        except WireError as exc:
            errors[index[b]] = exc
            continue
        raise AssertionError(f"item {index[b]}: a reading the batched checks reject was accepted alone")
    return rows.select(~bad)


def _flagged(rows: Rows) -> np.ndarray:
    """Rows holding a NaN or inf, or a negative range (B,)."""
    with np.errstate(over="ignore", invalid="ignore"):
        total = float(rows.ranges.sum()) + float(rows.bearings.sum()) + float(rows.goals.sum())
    if math.isfinite(total) and (not len(rows.ranges) or float(rows.ranges.min()) >= 0.0):
        return np.zeros(len(rows.ticks), dtype=bool)  # (an overflowing sum of finite values takes the long way)
    wrong = ~np.isfinite(rows.ranges) | (rows.ranges < 0) | ~np.isfinite(rows.bearings).all(axis=1)
    owner = np.repeat(np.arange(len(rows.ticks)), rows.counts)
    flagged = np.bincount(owner[wrong], minlength=len(rows.ticks)) > 0
    return flagged | ~np.isfinite(rows.goals).all(axis=1)


def _command(payload: bytes, dim: int):
    """(tick, step bytes, agent) of a well-formed command of `dim`, or None (Command.decode's to judge)."""
    data = _head(payload, "command", dim)
    if data is None:
        return None
    step, agent = data.get("step"), data.get("agent")
    if type(step) is not bytes or len(step) != 8 * dim or type(agent) is not str:
        return None
    return data["tick"], step, agent


@dataclass(frozen=True, eq=False)
class CommandRows:
    """Decoded commands: row b is input item index[b], answering ticks[b] with steps[b] (B, dim)
    from agents[b]. `others` maps every other input position to its Command (one `Command.decode`
    takes that the fast path does not, of any dimension) or the WireError that rejects it."""

    index: list
    ticks: list
    steps: np.ndarray
    agents: list
    others: dict


def decode_command_rows(payloads: list[bytes], dim: int) -> CommandRows:
    """Decode many commands of a `dim`-D run into rows, with no Command object for those."""
    others: dict = {}
    index, ticks, agents, pieces = [], [], [], []
    for i, payload in enumerate(payloads):
        got = _command(payload, dim)
        if got is None:
            try:
                others[i] = Command.decode(payload)
            except WireError as exc:
                others[i] = exc
            continue
        index.append(i)
        ticks.append(got[0])
        pieces.append(got[1])
        agents.append(got[2])
    steps = np.frombuffer(b"".join(pieces), dtype="<f8").reshape(len(pieces), dim).astype(float)
    finite = np.isfinite(steps).all(axis=1)
    if finite.all():
        return CommandRows(index, ticks, steps, agents, others)
    for b in np.flatnonzero(~finite).tolist():  # Command.decode names the problem (and must find one)
        try:
            Command.decode(payloads[index[b]])
        except WireError as exc:
            others[index[b]] = exc
            continue
        raise AssertionError(f"item {index[b]}: a command the batched check rejects was accepted alone")
    keep = finite.tolist()

    def kept(column: list) -> list:
        return [x for x, k in zip(column, keep) if k]

    return CommandRows(kept(index), kept(ticks), steps[finite], kept(agents), others)


def decode_commands(payloads: list[bytes], dim: int) -> list[Command | WireError]:
    """Decode many commands of a `dim`-D run: each item's Command, or the WireError that rejects it."""
    rows = decode_command_rows(payloads, dim)
    out: list = [rows.others.get(i) for i in range(len(payloads))]
    for b, (i, tick, agent) in enumerate(zip(rows.index, rows.ticks, rows.agents)):
        out[i] = Command(tick, rows.steps[b], agent)
    return out
