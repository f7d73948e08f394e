"""msgpack framing shared by every message: a map with a schema version `v`, arrays as
little-endian float64 bytes. Decoding failures raise WireError with a Rejection reason."""

from __future__ import annotations

import math
from enum import StrEnum
from typing import Any

import msgpack
import numpy as np

from tether.errors import WireError

VERSION = 1
INT_MAX = 2**63 - 1  # integers (ticks, seeds, counts) are int64; msgpack carries up to 2**64 - 1


class Rejection(StrEnum):
    """Why a message was dropped (the `reason` of WireError); counted per reason."""

    UNDECODABLE = "undecodable"
    VERSION = "version"
    SCHEMA = "schema"
    NON_FINITE = "non-finite"
    WRONG_TICK = "wrong-tick"
    UNKNOWN_ROBOT = "unknown-robot"
    NOT_CLAIMANT = "not-claimant"
    UNKNOWN_KEY = "unknown-key"


def pack(kind: str, body: dict[str, Any]) -> bytes:
    return msgpack.packb({"v": VERSION, "kind": kind, **body}, use_bin_type=True)


def unpack(payload: bytes, kind: str) -> dict[str, Any]:
    try:
        data = msgpack.unpackb(payload, raw=False, strict_map_key=True)
    except Exception as exc:  # msgpack raises several unrelated types
        raise WireError(Rejection.UNDECODABLE, f"not msgpack: {exc}") from None
    if not isinstance(data, dict):
        raise WireError(Rejection.UNDECODABLE, f"expected a map, got {type(data).__name__}")
    if type(data.get("v")) is not int or data["v"] != VERSION:  # (True and 1.0 equal 1)
        raise WireError(Rejection.VERSION, f"schema version {data.get('v')!r}, expected {VERSION}")
    if data.get("kind") != kind:
        raise WireError(Rejection.SCHEMA, f"kind {data.get('kind')!r}, expected {kind!r}")
    return data


def field(data: dict, name: str, kind: type | tuple[type, ...]) -> Any:
    if name not in data:
        raise WireError(Rejection.SCHEMA, f"missing field '{name}'")
    value, kinds = data[name], kind if isinstance(kind, tuple) else (kind,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        raise WireError(Rejection.SCHEMA, f"field '{name}' has type {type(value).__name__}")
    if type(value) is int and value > INT_MAX:
        raise WireError(Rejection.SCHEMA, f"field '{name}' is {value}, over 2**63 - 1")
    return value


def count(data: dict, name: str) -> int:
    """Field `name` as an integer >= 0."""
    value = field(data, name, int)
    if value < 0:
        raise WireError(Rejection.SCHEMA, f"field '{name}' must be >= 0, got {value}")
    return value


def counts(data: dict, name: str) -> dict[str, int]:
    """Field `name` as a map of names to integers >= 0 (rejections by reason)."""
    value = field(data, name, dict)
    for key in value:
        if not isinstance(key, str):
            raise WireError(Rejection.SCHEMA, f"field '{name}' has a key of type {type(key).__name__}")
        count(value, key)
    return value


def number(data: dict, name: str) -> float:
    value = float(field(data, name, (int, float)))
    if not math.isfinite(value):
        raise WireError(Rejection.NON_FINITE, f"field '{name}' is {value}")
    return value


def to_bytes(array: np.ndarray) -> bytes:
    return np.ascontiguousarray(array, dtype="<f8").tobytes()


def array(data: dict, name: str, width: int, rows: int | None = None) -> np.ndarray:
    """Decode field `name` as a float64 array of shape (rows, width); rows inferred if None."""
    raw = field(data, name, bytes)
    if len(raw) % (8 * width):
        raise WireError(Rejection.SCHEMA, f"field '{name}' has {len(raw)} bytes, not a multiple of {8 * width}")
    values = np.frombuffer(raw, dtype="<f8").reshape(-1, width)
    if rows is not None and values.shape[0] != rows:
        raise WireError(Rejection.SCHEMA, f"field '{name}' has {values.shape[0]} rows, expected {rows}")
    if not np.isfinite(values).all():
        raise WireError(Rejection.NON_FINITE, f"field '{name}' holds NaN or inf")
    return values
