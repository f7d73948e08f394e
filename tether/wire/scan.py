"""Compiled fast paths for the per-robot messages (`tether.wire.robots`), a tick's batch per call.

`pack_readings` writes, for every reading, exactly the bytes `msgpack.packb` writes for its map.
`scan_readings` and `scan_commands` read the messages of a batch in their canonical form (the keys
our encoders write, each once, in any order, with msgpack's shortest encodings) and say, per
message, where its fields lie; every message they do not fully understand is left to the decoder
in `tether.wire.robots` (`SLOW`), which accepts or rejects it with its reason. So the fast path
never decides what the reference decoder would decide differently: it only saves its work."""

from __future__ import annotations

import numpy as np

from tether.compiled import compiled

SLOW = -1
"""A message's status when the scanner leaves it to the reference decoder."""

INT_MAX = 2**63 - 1

# field codes: a key's position in KEYS
V, KIND, TICK, DIM, RANGES, BEARINGS, GOAL, STEP, AGENT = range(9)
KEYS = ("v", "kind", "tick", "dim", "ranges", "bearings", "goal", "step", "agent")
READING, COMMAND = b"reading", b"command"


def _table(names) -> np.ndarray:
    """Each name as a row of bytes, zero-padded (numba compares them byte by byte)."""
    width = max(len(n) for n in names)
    table = np.zeros((len(names), width + 1), dtype=np.uint8)
    for row, name in enumerate(names):
        data = name.encode() if isinstance(name, str) else name
        table[row, 0] = len(data)
        table[row, 1 : 1 + len(data)] = np.frombuffer(data, dtype=np.uint8)
    return table


_KEYS = _table(KEYS)
_KINDS = _table([READING, COMMAND])


@compiled
def _matches(buf, at, length, table, row):
    if table[row, 0] != length:
        return False
    for k in range(length):  # noqa: SIM110 (compiled: no generators)
        if buf[at + k] != table[row, 1 + k]:
            return False
    return True


@compiled
def _big(buf, at, size):
    value = 0
    for k in range(size):
        value = (value << 8) | buf[at + k]
    return value


@compiled
def _uint(buf, at, end):
    """(value, next) of a msgpack non-negative integer in its shortest form at `at`; (-1, at) if not."""
    if at >= end:
        return -1, at
    head = buf[at]
    if head <= 0x7F:
        return np.int64(head), at + 1
    sizes = (1, 2, 4, 8)
    if 0xCC <= head <= 0xCF:
        size = sizes[head - 0xCC]
        if at + 1 + size > end:
            return -1, at
        if size == 8 and buf[at + 1] >= 0x80:
            return -1, at  # above INT_MAX
        value = np.int64(0)
        for k in range(size):
            value = (value << 8) | np.int64(buf[at + 1 + k])
        if value < (0x80 if size == 1 else 1 << (8 * size // 2)):
            return -1, at  # not the shortest form: leave it to the decoder
        return value, at + 1 + size
    return -1, at


@compiled
def _str(buf, at, end):
    """(start, length, next) of a str (fixstr or str8, ASCII only); (-1, 0, at) otherwise."""
    if at >= end:
        return -1, 0, at
    head = buf[at]
    if 0xA0 <= head <= 0xBF:
        start, length = at + 1, head - 0xA0
    elif head == 0xD9 and at + 1 < end:
        start, length = at + 2, np.int64(buf[at + 1])
    else:
        return -1, 0, at
    if start + length > end:
        return -1, 0, at
    for k in range(start, start + length):
        if buf[k] >= 0x80:
            return -1, 0, at  # (UTF-8 beyond ASCII: the decoder's to judge)
    return start, length, start + length


@compiled
def _bin(buf, at, end):
    """(start, length, next) of a bin 8/16/32; (-1, 0, at) otherwise."""
    if at >= end:
        return -1, 0, at
    head = buf[at]
    if head == 0xC4:
        size = 1
    elif head == 0xC5:
        size = 2
    elif head == 0xC6:
        size = 4
    else:
        return -1, 0, at
    if at + 1 + size > end:
        return -1, 0, at
    length = _big(buf, at + 1, size)
    start = at + 1 + size
    if start + length > end:
        return -1, 0, at
    return start, length, start + length


@compiled
def _map(buf, at, end, keys, kinds, kind, fields):
    """Fill `fields` (9, 2): per key code, (start, length) of its value (ints: value, -2); return
    False unless the message at [at, end) is a fixmap of known keys, each once, and nothing else."""
    fields[:, 0] = -1
    if at >= end or not 0x80 <= buf[at] <= 0x8F:
        return False
    count, at = buf[at] - 0x80, at + 1
    for _ in range(count):
        start, length, at = _str(buf, at, end)
        if start < 0:
            return False
        code = -1
        for row in range(keys.shape[0]):
            if _matches(buf, start, length, keys, row):
                code = row
                break
        if code < 0 or fields[code, 0] != -1:
            return False  # an unknown or repeated key
        if code == V or code == TICK or code == DIM:  # noqa: SIM109 (compiled: plain comparisons)
            value, at = _uint(buf, at, end)
            if value < 0:
                return False
            fields[code, 0], fields[code, 1] = value, -2
        elif code == KIND or code == AGENT:  # noqa: SIM109
            start, length, at = _str(buf, at, end)
            if start < 0:
                return False
            fields[code, 0], fields[code, 1] = start, length
        else:
            start, length, at = _bin(buf, at, end)
            if start < 0:
                return False
            fields[code, 0], fields[code, 1] = start, length
    if at != end or fields[V, 0] != 1 or fields[KIND, 0] < 0 or fields[TICK, 0] < 0 or fields[DIM, 0] < 0:
        return False
    return _matches(buf, fields[KIND, 0], fields[KIND, 1], kinds, kind)


@compiled
def _scan_readings(buf, ends, dim, keys, kinds):
    """Per message: tick (SLOW if left to the decoder) and (start, length) of ranges, bearings, goal."""
    count = len(ends) - 1
    ticks = np.full(count, SLOW, dtype=np.int64)
    where = np.full((count, 6), -1, dtype=np.int64)
    fields = np.empty((9, 2), dtype=np.int64)
    for m in range(count):
        if not _map(buf, ends[m], ends[m + 1], keys, kinds, 0, fields):
            continue
        if fields[STEP, 0] >= 0 or fields[AGENT, 0] >= 0 or fields[DIM, 0] != dim:
            continue
        if fields[RANGES, 0] < 0 or fields[BEARINGS, 0] < 0:
            continue
        rows = fields[RANGES, 1] // 8
        if fields[RANGES, 1] % 8 or fields[BEARINGS, 1] != 8 * rows * (dim - 1):
            continue
        if fields[GOAL, 0] >= 0 and fields[GOAL, 1] != 8 * dim:
            continue
        ticks[m] = fields[TICK, 0]
        where[m, 0], where[m, 1] = fields[RANGES, 0], fields[RANGES, 1]
        where[m, 2], where[m, 3] = fields[BEARINGS, 0], fields[BEARINGS, 1]
        where[m, 4], where[m, 5] = fields[GOAL, 0], fields[GOAL, 1]
    return ticks, where


def scan_readings(buffer: np.ndarray, ends: np.ndarray, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """For the messages buffer[ends[m]:ends[m + 1]]: each one's tick (SLOW: not in canonical form,
    or not valid) and the (start, length) in `buffer` of its ranges, bearings and goal (−1: none)."""
    return _scan_readings(buffer, ends, dim, _KEYS, _KINDS)


@compiled
def _scan_commands(buf, ends, dim, keys, kinds):
    """Per message: tick (SLOW if left to the decoder), (start, length) of step and agent, and
    whether its agent's bytes equal the previous message's."""
    count = len(ends) - 1
    ticks = np.full(count, SLOW, dtype=np.int64)
    where = np.full((count, 4), -1, dtype=np.int64)
    same = np.zeros(count, dtype=np.bool_)
    fields = np.empty((9, 2), dtype=np.int64)
    last, last_length = -1, -1
    for m in range(count):
        if not _map(buf, ends[m], ends[m + 1], keys, kinds, 1, fields):
            continue
        if fields[RANGES, 0] >= 0 or fields[BEARINGS, 0] >= 0 or fields[GOAL, 0] >= 0 or fields[DIM, 0] != dim:
            continue
        if fields[STEP, 0] < 0 or fields[STEP, 1] != 8 * dim or fields[AGENT, 0] < 0:
            continue
        ticks[m] = fields[TICK, 0]
        where[m, 0], where[m, 1] = fields[STEP, 0], fields[STEP, 1]
        start, length = fields[AGENT, 0], fields[AGENT, 1]
        where[m, 2], where[m, 3] = start, length
        if length == last_length:
            equal = True
            for k in range(length):
                if buf[start + k] != buf[last + k]:
                    equal = False
                    break
            same[m] = equal
        last, last_length = start, length
    return ticks, where, same


def scan_commands(buffer: np.ndarray, ends: np.ndarray, dim: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the messages buffer[ends[m]:ends[m + 1]]: each one's tick (SLOW as in `scan_readings`),
    the (start, length) of its step and agent, and whether its agent is the previous scanned one's."""
    return _scan_commands(buffer, ends, dim, _KEYS, _KINDS)


@compiled
def gather(buf, starts, lengths):
    """The byte ranges buf[starts[k]:starts[k] + lengths[k]] laid end to end (skipping starts < 0)."""
    total = 0
    for k in range(len(starts)):
        if starts[k] >= 0:
            total += lengths[k]
    out = np.empty(total, dtype=np.uint8)
    at = 0
    for k in range(len(starts)):
        if starts[k] < 0:
            continue
        out[at : at + lengths[k]] = buf[starts[k] : starts[k] + lengths[k]]
        at += lengths[k]
    return out


# ---------------------------------------------------------------- encoding


@compiled
def _put_key(out, at, keys, code):
    length = keys[code, 0]
    out[at] = 0xA0 + length
    out[at + 1 : at + 1 + length] = keys[code, 1 : 1 + length]
    return at + 1 + length


@compiled
def _put_uint(out, at, value):
    if value <= 0x7F:
        out[at] = value
        return at + 1
    if value <= 0xFF:
        head, size = 0xCC, 1
    elif value <= 0xFFFF:
        head, size = 0xCD, 2
    elif value <= 0xFFFFFFFF:
        head, size = 0xCE, 4
    else:
        head, size = 0xCF, 8
    out[at] = head
    for k in range(size):
        out[at + size - k] = (value >> (8 * k)) & 0xFF
    return at + 1 + size


@compiled
def _put_bin(out, at, data, lo, hi):
    length = hi - lo
    if length <= 0xFF:
        out[at], at = 0xC4, at + 1
        out[at], at = length, at + 1
    elif length <= 0xFFFF:
        out[at] = 0xC5
        out[at + 1], out[at + 2] = (length >> 8) & 0xFF, length & 0xFF
        at += 3
    else:
        out[at] = 0xC6
        for k in range(4):
            out[at + 4 - k] = (length >> (8 * k)) & 0xFF
        at += 5
    out[at : at + length] = data[lo:hi]
    return at + length


@compiled
def _pack_readings(tick, dim, offsets, ranges, bearings, goals, leaders, keys, kinds):
    count = len(offsets) - 1
    width = 8 * (dim - 1)
    ends = np.zeros(count + 1, dtype=np.int64)
    for m in range(count):  # room for each: its header (≤ 62 bytes; the goal's 10 more) and arrays
        rows = offsets[m + 1] - offsets[m]
        ends[m + 1] = ends[m] + 64 + 8 * rows + width * rows + (8 * dim + 16 if leaders[m] else 0)
    out = np.empty(ends[count], dtype=np.uint8)
    at = 0
    for m in range(count):
        begin = at
        out[at], at = (0x87 if leaders[m] else 0x86), at + 1
        at = _put_key(out, at, keys, V)
        out[at], at = 1, at + 1
        at = _put_key(out, at, keys, KIND)
        out[at], at = 0xA0 + kinds[0, 0], at + 1
        out[at : at + kinds[0, 0]] = kinds[0, 1 : 1 + kinds[0, 0]]
        at += kinds[0, 0]
        at = _put_key(out, at, keys, TICK)
        at = _put_uint(out, at, tick)
        at = _put_key(out, at, keys, DIM)
        out[at], at = dim, at + 1
        at = _put_key(out, at, keys, RANGES)
        at = _put_bin(out, at, ranges, 8 * offsets[m], 8 * offsets[m + 1])
        at = _put_key(out, at, keys, BEARINGS)
        at = _put_bin(out, at, bearings, width * offsets[m], width * offsets[m + 1])
        if leaders[m]:
            at = _put_key(out, at, keys, GOAL)
            at = _put_bin(out, at, goals, 8 * dim * m, 8 * dim * (m + 1))
        ends[m] = begin
    ends[count] = at
    return out[:at], ends


def pack_readings(tick: int, dim: int, offsets, ranges, bearings, goals, leaders) -> tuple[np.ndarray, np.ndarray]:
    """Every reading's message as `msgpack.packb` writes it, laid end to end: (bytes, ends) with
    message m at bytes[ends[m]:ends[m + 1]]. Arrays are little-endian float64."""
    as_bytes = lambda a: np.ascontiguousarray(a, dtype="<f8").reshape(-1).view(np.uint8)  # noqa: E731
    return _pack_readings(
        tick, dim, offsets, as_bytes(ranges), as_bytes(bearings), as_bytes(goals), leaders, _KEYS, _KINDS
    )


@compiled
def _put_str(out, at, data):
    length = len(data)
    if length <= 31:
        out[at], at = 0xA0 + length, at + 1
    elif length <= 0xFF:
        out[at], out[at + 1], at = 0xD9, length, at + 2
    elif length <= 0xFFFF:
        out[at], out[at + 1], out[at + 2], at = 0xDA, (length >> 8) & 0xFF, length & 0xFF, at + 3
    else:
        out[at] = 0xDB
        for k in range(4):
            out[at + 4 - k] = (length >> (8 * k)) & 0xFF
        at += 5
    out[at : at + length] = data
    return at + length


@compiled
def _pack_commands(ticks, dim, steps, agent, keys, kinds):
    count = len(ticks)
    out = np.empty(count * (64 + 8 * dim + len(agent)), dtype=np.uint8)  # a header is at most 58 bytes
    ends = np.zeros(count + 1, dtype=np.int64)
    at = 0
    for m in range(count):
        ends[m] = at
        out[at], at = 0x86, at + 1
        at = _put_key(out, at, keys, V)
        out[at], at = 1, at + 1
        at = _put_key(out, at, keys, KIND)
        out[at], at = 0xA0 + kinds[1, 0], at + 1
        out[at : at + kinds[1, 0]] = kinds[1, 1 : 1 + kinds[1, 0]]
        at += kinds[1, 0]
        at = _put_key(out, at, keys, TICK)
        at = _put_uint(out, at, ticks[m])
        at = _put_key(out, at, keys, DIM)
        out[at], at = dim, at + 1
        at = _put_key(out, at, keys, STEP)
        at = _put_bin(out, at, steps, 8 * dim * m, 8 * dim * (m + 1))
        at = _put_key(out, at, keys, AGENT)
        at = _put_str(out, at, agent)
    ends[count] = at
    return out[:at], ends


def pack_commands(ticks: np.ndarray, steps: np.ndarray, agent: str) -> tuple[np.ndarray, np.ndarray]:
    """Every command's message (tick m, step m, from `agent`) as `msgpack.packb` writes it, laid
    end to end as `pack_readings` lays readings."""
    raw = np.ascontiguousarray(steps, dtype="<f8")
    return _pack_commands(
        np.ascontiguousarray(ticks, dtype=np.int64),
        raw.shape[1],
        raw.reshape(-1).view(np.uint8),
        np.frombuffer(agent.encode(), dtype=np.uint8),
        _KEYS,
        _KINDS,
    )
