"""Hypothesis strategies for random readings, shared by the steering and batch tests."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from tether.params import Params
from tether.wire import Reading

P = Params()
RANGE = st.one_of(st.floats(0.0, P.d_max + P.range_error), st.sampled_from([0.0, P.d0, P.d_m, P.d_max + P.range_error]))
ANGLE = st.floats(-math.pi, math.pi)
ZENITH = st.floats(0.0, math.pi)


@st.composite
def readings(draw, dim: int, most: int = 8, clustered: bool | None = None) -> Reading:
    count = draw(st.integers(0, most))
    ranges = np.array(draw(st.lists(RANGE, min_size=count, max_size=count)), dtype=float)
    if dim == 2:
        bearings = np.array(draw(st.lists(ANGLE, min_size=count, max_size=count)), dtype=float).reshape(count, 1)
    else:
        pairs = draw(st.lists(st.tuples(ANGLE, ZENITH), min_size=count, max_size=count))
        bearings = np.array(pairs, dtype=float).reshape(count, 2)
    if count and (draw(st.booleans()) if clustered is None else clustered):  # bunched up: corners
        spread = draw(st.sampled_from([0.05, 0.5, 1.3]))
        bearings = bearings[:1] + spread * (bearings - bearings[:1]) / (2 * math.pi)
    if count > 1 and draw(st.booleans()):  # coincident neighbours
        ranges[-1], bearings[-1] = ranges[0], bearings[0]
    goal = None
    if draw(st.integers(0, 3)) == 0:
        raw = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=dim, max_size=dim)))
        goal = raw / np.linalg.norm(raw) if np.linalg.norm(raw) > 1e-3 else np.eye(dim)[0]
    return Reading(draw(st.integers(0, 10**6)), dim, ranges, bearings, goal)
