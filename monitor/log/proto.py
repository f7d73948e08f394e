"""Protobuf's wire format, for the fields the log writes itself: repeated doubles straight from
their arrays (no Python float per element), and the scene's entity fields. The bytes are
`SerializeToString`'s for the same message (proto3: fields in number order, a field at its default
left out, repeated numbers packed); tests/monitor/test_log.py and test_scene.py hold them to it."""

from __future__ import annotations

import numpy as np

_LEN, _VARINT, _I64 = 2, 0, 1


def varint(value: int) -> bytes:
    """One varint (a negative int32 or int64 as its 64-bit two's complement, ten bytes)."""
    if 0 <= value < 0x80:
        return _ONE[value]
    value &= (1 << 64) - 1
    out = bytearray()
    while value > 0x7F:
        out.append(value & 0x7F | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


_ONE = [bytes((v,)) for v in range(0x80)]  # the varints of one byte
_KEYS: dict[tuple[int, int], bytes] = {}


def key(number: int, wire: int) -> bytes:
    found = _KEYS.get((number, wire))
    if found is None:
        found = _KEYS[number, wire] = varint(number << 3 | wire)
    return found


def uint(number: int, value: int) -> bytes:
    """An integer field (int32, int64, uint32, uint64 or bool); nothing at 0."""
    return key(number, _VARINT) + varint(int(value)) if value else b""


def length(number: int, data: bytes) -> bytes:
    """A length-delimited field (string, bytes, message or packed numbers); nothing when empty."""
    return key(number, _LEN) + varint(len(data)) + data if data else b""


def message(number: int, data: bytes) -> bytes:
    """A message field, written even when its message is empty."""
    return key(number, _LEN) + varint(len(data)) + data


def doubles(number: int, values: np.ndarray) -> bytes:
    """A packed repeated double field."""
    return length(number, np.ascontiguousarray(values, dtype="<f8").tobytes())
