"""The law's rows and segments, compiled with numba. Every computation of the law (`steps`,
`bounds`, `safe`, `rngbound`, `corner`) is a loop over one reading's rows (a segment), in the
reading's own canonical order (`ordered`), so no value of one reading enters the arithmetic of
another and a robot's step is the same bit for bit whether it is steered alone or among thousands,
in whatever grouping and order. Sums run over the rows in that order; there is no other
implementation to differ from. A vector's length is `norm`'s, √((v₀² + v₁²) + v₂²), everywhere."""

from __future__ import annotations

import math

import numpy as np

from tether.compiled import compiled
from tether.readings import Readings


@compiled
def norm(row):
    """|row| of one vector, always as √((v₀² + v₁²) + v₂²): the one length of the law."""
    square = 0.0
    for k in range(row.shape[0]):
        square += row[k] * row[k]
    return math.sqrt(square)


@compiled
def _norms(v):
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        out[i] = norm(v[i])
    return out


def norms(v: np.ndarray) -> np.ndarray:
    """Euclidean length of each row of v (N, dim), always as √((v₀² + v₁²) + v₂²)."""
    return _norms(np.ascontiguousarray(v, dtype=np.float64))


@compiled
def _before(ranges, bearings, a, b):
    """Whether row a sorts before row b: by range, then by each bearing."""
    if ranges[a] != ranges[b]:
        return ranges[a] < ranges[b]
    for k in range(bearings.shape[1]):
        if bearings[a, k] != bearings[b, k]:
            return bearings[a, k] < bearings[b, k]
    return False


RANKED_MAX = 64
"""Segments up to this many rows are sorted by counting each row's place (branch-free,
vectorised) when their ranges are distinct numbers; others, and longer ones, by insertion."""


@compiled
def counted_places(values, count, place, taken):
    """Each of values[:count]'s place in their sorted order, the count of smaller ones, into
    place[:count] when they are distinct and not NaN (the one order there is); False otherwise.
    taken: room for `count` flags."""
    for a in range(count):
        if values[a] != values[a]:
            return False
        taken[a] = False
    for a in range(count):
        value, less = values[a], 0
        for b in range(count):
            less += values[b] < value
        if taken[less]:  # two equal values: the caller sorts them its own way
            return False
        taken[less] = True
        place[a] = less
    return True


@compiled
def _ranked(offsets, ranges, s, order, r, places, taken):
    """Segment s sorted by range into `order` by counting places (`counted_places`), when its
    ranges are distinct and not NaN; False, `order` untouched, otherwise (bearings decide a tie:
    insertion). r, places, taken: room for the segment's rows."""
    lo, hi = offsets[s], offsets[s + 1]
    n = hi - lo
    for a in range(n):
        r[a] = ranges[lo + a]
    if not counted_places(r, n, places, taken):
        return False
    for a in range(n):
        order[lo + places[a]] = lo + a
    return True


@compiled
def canonical(offsets, ranges, bearings):
    """The permutation sorting each segment's rows by range, then bearings, stably (by counting
    or insertion: a reading has tens of rows): the order the law works in, so a step never depends
    on the order in which a sensor lists its neighbours."""
    order = np.arange(len(ranges))
    r, places, taken = np.empty(RANKED_MAX), np.empty(RANKED_MAX, np.int64), np.empty(RANKED_MAX, np.bool_)
    for s in range(len(offsets) - 1):
        if offsets[s + 1] - offsets[s] <= RANKED_MAX and _ranked(offsets, ranges, s, order, r, places, taken):
            continue
        for i in range(offsets[s] + 1, offsets[s + 1]):
            row = order[i]
            j = i - 1
            while j >= offsets[s] and _before(ranges, bearings, row, order[j]):
                order[j + 1] = order[j]
                j -= 1
            order[j + 1] = row
    return order


@compiled
def _ordered(offsets, ranges, bearings):
    order = canonical(offsets, ranges, bearings)
    r, b = ranges[order], bearings[order]
    units = _units(b)
    x = np.empty_like(units)
    for i in range(len(r)):
        for k in range(units.shape[1]):
            x[i, k] = r[i] * units[i, k]
    return r, b, units, x


def ordered(readings: Readings) -> tuple[Readings, np.ndarray, np.ndarray]:
    """The readings with each one's rows in canonical order (by range, then bearings), with their
    unit directions û and positions x̂ = r̂·û (T, dim), in one pass."""
    r, b, units, x = _ordered(readings.offsets, readings.ranges, readings.bearings)
    ordered_ = Readings.checked(readings.dim, readings.offsets, r, b, readings.goals, readings.leaders)
    return ordered_, units, x


@compiled
def _units(bearings):
    units = np.empty((bearings.shape[0], bearings.shape[1] + 1))
    for i in range(bearings.shape[0]):
        if bearings.shape[1] == 1:
            units[i, 0] = math.cos(bearings[i, 0])
            units[i, 1] = math.sin(bearings[i, 0])
        else:
            sine = math.sin(bearings[i, 1])
            units[i, 0] = sine * math.cos(bearings[i, 0])
            units[i, 1] = sine * math.sin(bearings[i, 0])
            units[i, 2] = math.cos(bearings[i, 1])
    return units


def unit_directions(bearings: np.ndarray) -> np.ndarray:
    """Unit vectors of bearings (T, dim − 1), eq. 2: 2D (cos θ, sin θ); 3D (sin θ cos φ,
    sin θ sin φ, cos θ) from columns [azimuth φ, zenith θ]."""
    return _units(np.ascontiguousarray(bearings, dtype=np.float64))
