"""Small validators shared by the Scenario dataclass and the file parser; each raises
ScenarioError naming the (dotted) field."""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from tether.errors import ScenarioError

UNIT_TOLERANCE = 1e-9
WIRE_INT = 2**63 - 1
"""The largest integer every message and log record carries (a signed 64-bit integer)."""


def kind(value) -> str:
    return type(value).__name__


def integer(value, field: str, low: int | None = None, high: int = WIRE_INT) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Integral):
        raise ScenarioError(field, f"must be an integer, got {kind(value)} {value!r}")
    value = int(value)
    if low is not None and value < low:
        raise ScenarioError(field, f"must be >= {low}, got {value}")
    if value > high:
        raise ScenarioError(field, f"must be <= {high}, got {value}")
    return value


def number(value, field: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real):
        raise ScenarioError(field, f"must be a number, got {kind(value)} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ScenarioError(field, f"must be finite, got {value}")
    return value


def positive(value, field: str) -> float:
    value = number(value, field)
    if value <= 0:
        raise ScenarioError(field, f"must be > 0, got {value:g}")
    return value


def text(value, field: str) -> str:
    if not isinstance(value, str):
        raise ScenarioError(field, f"must be a string, got {kind(value)} {value!r}")
    return value


def choice(value, field: str, options: tuple[str, ...]) -> str:
    value = text(value, field)
    if value not in options:
        raise ScenarioError(field, f"must be one of {', '.join(options)}, got {value!r}")
    return value


def table(value, field: str, allowed: tuple[str, ...], top: tuple[str, ...] = ()) -> dict:
    """A mapping whose keys are all in `allowed`; None values count as absent. A key of `top`
    found here gets TOML's classic hint: top-level keys must precede the first [table]."""
    if not isinstance(value, dict):
        raise ScenarioError(field, f"must be a table, got {kind(value)}")
    for key in value:
        if not isinstance(key, str) or key not in allowed:
            where = f"{field}.{key}" if field else str(key)
            hint = f"; top-level '{key}' must come before the first [table]" if key in top else ""
            raise ScenarioError(where, f"unknown key (allowed: {', '.join(allowed)}){hint}")
    return {k: v for k, v in value.items() if v is not None}


def sequence(value, field: str) -> list:
    if isinstance(value, np.ndarray):
        return list(value)
    if not isinstance(value, (list, tuple)):
        raise ScenarioError(field, f"must be a list, got {kind(value)}")
    return list(value)


def vector(value, field: str, dim: int) -> np.ndarray:
    items = sequence(value, field)
    if len(items) != dim:
        raise ScenarioError(field, f"expected {dim} coordinates (dim = {dim}), got {len(items)}")
    return np.array([number(x, f"{field}[{i}]") for i, x in enumerate(items)], dtype=float)


def matrix(value, field: str, width: int) -> np.ndarray:
    """A non-empty (rows, width) float array, validated row by row (fast path for clean arrays)."""
    if (
        isinstance(value, np.ndarray)
        and value.dtype.kind in "iuf"
        and value.ndim == 2
        and value.shape[1] == width
        and len(value)
        and np.isfinite(value).all()
    ):
        return np.array(value, dtype=float)
    rows = sequence(value, field)
    if not rows:
        raise ScenarioError(field, "must not be empty")
    return np.stack([vector(row, f"{field}[{i}]", width) for i, row in enumerate(rows)])


def direction(value, field: str, dim: int) -> np.ndarray:
    """A unit vector from a vector (any nonzero length) or, in 2D, an angle in degrees from +x."""
    if dim == 2 and not isinstance(value, (list, tuple, np.ndarray)):
        angle = math.radians(number(value, field))
        return np.array([math.cos(angle), math.sin(angle)])
    if not isinstance(value, (list, tuple, np.ndarray)):
        raise ScenarioError(field, f"must be a {dim}-vector in 3D (an angle only in 2D), got {kind(value)}")
    v = vector(value, field, dim)
    norm = float(np.linalg.norm(v))
    if norm == 0:
        raise ScenarioError(field, "must be a nonzero vector")
    return v if abs(norm - 1.0) <= UNIT_TOLERANCE else v / norm


def frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.flags.writeable = False
    return array
