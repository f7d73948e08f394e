"""Hypothesis strategies for the law's tests: single readings and batches of `tether.readings.Readings`
(2D and 3D, followers and leaders, empty readings, neighbours exactly at d0, d_m, d_max and beyond,
bunched-up bearings that make corners, coincident neighbours), and the parameters of every mode."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from tether.params import BOUND_MODES, COSTS, Params
from tether.readings import Readings

P = Params()
EDGES = (0.0, P.d0, P.d_m, P.d_max, P.d_max + P.range_error)
RANGE = st.one_of(st.floats(0.0, P.d_max + P.range_error), st.sampled_from(EDGES))
ANGLE = st.one_of(st.floats(-math.pi, math.pi), st.floats(-4.0, 4.0))  # sensed angles may leave [−π, π]
ZENITH = st.one_of(
    st.floats(0.0, math.pi), st.floats(-0.3, math.pi + 0.3), st.sampled_from([0.0, math.pi / 2, math.pi])
)


@st.composite
def goals(draw, dim: int) -> np.ndarray:
    """A leader's goal: mostly a unit direction, sometimes unnormalised, rarely zero."""
    kind = draw(st.integers(0, 9))
    if kind == 0:
        return np.zeros(dim)
    raw = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=dim, max_size=dim)))
    if np.linalg.norm(raw) < 1e-3:
        raw = np.eye(dim)[draw(st.integers(0, dim - 1))]
    return raw * draw(st.sampled_from([2.5, 0.1])) if kind == 1 else raw / np.linalg.norm(raw)


@st.composite
def reading_parts(
    draw, dim: int, most: int = 8, clustered: bool | None = None, leader: bool | None = None, edges: bool = False
):
    """(ranges (M,), bearings (M, dim − 1), goal (dim,) or None) of one reading; with `edges`,
    every range is one of EDGES (0, d0, d_m, d_max, d_max + Δr)."""
    count = draw(st.integers(0, most))
    ranges = np.array(draw(st.lists(st.sampled_from(EDGES) if edges else RANGE, min_size=count, max_size=count)))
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
    is_leader = draw(st.integers(0, 3)) == 0 if leader is None else leader
    return ranges, bearings, draw(goals(dim)) if is_leader else None


def single(dim: int, most: int = 8, clustered: bool | None = None, leader: bool | None = None, edges: bool = False):
    """One reading, as a batch of one."""
    parts = reading_parts(dim, most, clustered, leader, edges)
    return parts.map(lambda p: Readings.one(p[0], p[1], p[2], dim=dim))


def batches(
    dim: int, most: int = 8, size: int = 8, min_size: int = 0, clustered: bool | None = None, edges: bool = False
):
    """A batch of min_size..size readings of one dimension."""
    return st.lists(single(dim, most, clustered, edges=edges), min_size=min_size, max_size=size).map(
        lambda parts: Readings.concat(parts, dim)
    )


def params(bounds=BOUND_MODES, costs=COSTS, gains=(0.07, 0.5, 3.0), angles=(0.0, 12.0, 45.0), speeds=(0.3, 3.0, 30.0)):
    """Params over the modes, costs, gains, angle errors, v_max, leader speeds and, in mode 'rng',
    the leader's and the followers' certificates."""
    return st.builds(
        lambda bound, cost, v_max, gain, angle, speed, margin, certificates: Params(
            bound=bound,
            cost=cost,
            v_max=v_max,
            gain=gain,
            angle_error_deg=angle,
            leader_speed=speed,
            margin=margin,
            certificate=certificates[0],
            follower_certificate=certificates[1],
        ),
        st.sampled_from(bounds),
        st.sampled_from(costs),
        st.one_of(st.none(), st.floats(0.01, 2.0)),
        st.sampled_from(gains),
        st.sampled_from(angles),
        st.sampled_from(speeds),
        st.sampled_from([1e-9, 1e-9, 0.0]),
        st.sampled_from(
            [("joint", "none"), ("joint", "joint"), ("basic", "basic"), ("none", "none"), ("basic", "joint")]
        ),
    )


def reading_of(x, goal=None) -> Readings:
    """The exact reading of body-frame positions x (M, dim), as a batch of one."""
    x = np.asarray(x, float)
    dim = x.shape[1]
    r = np.linalg.norm(x, axis=1)
    if dim == 2:
        bearings = np.arctan2(x[:, 1], x[:, 0])[:, None]
    else:
        zenith = np.arccos(np.clip(x[:, 2] / np.where(r > 0, r, 1.0), -1.0, 1.0))
        bearings = np.stack([np.arctan2(x[:, 1], x[:, 0]), zenith], 1)
    return Readings.one(r, bearings, goal, dim=dim)


def reading2(ranges, degrees, goal=None) -> Readings:
    """A 2D reading from ranges and bearings in degrees."""
    return Readings.one(np.asarray(ranges, float), np.radians(np.asarray(degrees, float)).reshape(-1, 1), goal, dim=2)


def reading3(ranges, angles, goal=None) -> Readings:
    """A 3D reading from ranges and [azimuth, zenith] pairs in radians."""
    return Readings.one(np.asarray(ranges, float), np.asarray(angles, float).reshape(-1, 2), goal, dim=3)


def unit(deg: float) -> np.ndarray:
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])
