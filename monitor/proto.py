"""Protocol Buffers, as much as the per-robot mirror needs: the wire encoding of scalar and packed
fields, and the FileDescriptorSet a `protobuf` schema record carries (Foxglove decodes a
protobuf channel from it). Written by hand: the format is small and stable, and the wire's
little-endian float64 arrays are already the bytes of a packed `repeated double`."""

from __future__ import annotations

import struct
from dataclasses import dataclass

VARINT, I64, LEN = 0, 1, 2  # wire types
DOUBLE, UINT64, UINT32, STRING = 1, 4, 13, 9  # FieldDescriptorProto.Type
OPTIONAL, REPEATED = 1, 3  # FieldDescriptorProto.Label
ENCODING = "protobuf"  # both the schema encoding and the message encoding of such a channel


def _varint(value: int) -> bytes:
    out = bytearray()
    while value > 0x7F:
        out.append(value & 0x7F | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


_SMALL = [_varint(v) for v in range(1 << 14)]  # every length of a mirror's field, most ticks


def varint(value: int) -> bytes:
    """Base-128 varint of a non-negative integer."""
    return _SMALL[value] if value < 16384 else _varint(value)


def key(number: int, wire: int) -> bytes:
    """A field's key; made once per field, it is what the encoders below take."""
    return varint(number << 3 | wire)


def uint(field: bytes, value: int) -> bytes:
    """An integer field (omitted at 0, proto3's default)."""
    return field + varint(value) if value else b""


def length(field: bytes, data: bytes) -> bytes:
    """A length-delimited field: bytes, a string, a nested message or a packed array."""
    return field + varint(len(data)) + data


def packed(field: bytes, raw: bytes) -> bytes:
    """A packed `repeated double` from its little-endian float64 bytes (omitted when empty)."""
    return field + varint(len(raw)) + raw if raw else b""


_DOUBLE = struct.Struct("<d")


def double(field: bytes, value: float) -> bytes:
    return field + _DOUBLE.pack(value)


def string(field: bytes, text: str) -> bytes:
    return length(field, text.encode())


@dataclass(frozen=True)
class Field:
    name: str
    number: int
    type: int
    repeated: bool = False


def descriptor(package: str, message: str, fields: list[Field]) -> bytes:
    """A FileDescriptorSet of one proto3 file that declares `package.message` with `fields`."""
    def lk(n: int) -> bytes:
        return key(n, LEN)

    def vk(n: int) -> bytes:
        return key(n, VARINT)

    body = b"".join(length(lk(2), string(lk(1), f.name) + uint(vk(3), f.number)
                           + uint(vk(4), REPEATED if f.repeated else OPTIONAL) + uint(vk(5), f.type)
                           + string(lk(10), f.name)) for f in fields)
    file = (string(lk(1), f"{package}/{message}.proto") + string(lk(2), package)
            + length(lk(4), string(lk(1), message) + body) + string(lk(12), "proto3"))
    return length(lk(1), file)


def schema(package: str, message: str, description: str, fields: list[Field]) -> dict:
    """A schema as the recorder takes it: `title` the full message name, `data` its descriptor."""
    return {"title": f"{package}.{message}", "description": description, "encoding": ENCODING,
            "data": descriptor(package, message, fields)}
