"""law.steer's decisions in closed form (paper §III, §IV): the bound of eq. 3, the corner
exemptions of eq. 10 in modes 'corner' and 'corner-all', v_max after the bound, lone robots, and
the other modes' steps as limit(limit(desired, bound), v_max) bit for bit."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from law_strategies import batches, params, reading2, reading3, unit

from tether import law
from tether.law.steps import limit
from tether.params import Params
from tether.readings import Readings

P = Params()

CORNER_FOLLOWER = reading2([12.5, 12.0], [10.0, 40.0])  # near d_m, directions 30° apart
NOT_A_CORNER = reading2([12.0, 12.0, 12.0], [0.0, 120.0, 240.0 + 30.0])


def one(params: Params, reading: Readings):
    """The decision on a batch of one, as scalars and rows."""
    d = law.steer(params, reading, corners=True)
    return d.steps[0], d.desired[0], float(d.bounds[0]), bool(d.corners[0])


def test_steer_scales_the_step_to_the_bound():
    params = Params(gain=1.0)
    step, desired, bound, corner = one(params, NOT_A_CORNER)
    b = (params.d_m - 12.0) / 2 - params.margin
    assert bound == pytest.approx(b) and not corner
    assert np.linalg.norm(desired) > b
    assert np.linalg.norm(step) == pytest.approx(b)
    assert np.linalg.norm(step) <= b
    np.testing.assert_allclose(step / b, desired / np.linalg.norm(desired))


def test_lone_robots():
    step, _, bound, corner = one(P, reading2([], []))
    assert step.tolist() == [0.0, 0.0] and bound == 0.0 and not corner
    step, _, bound, corner = one(P, reading3([], np.zeros((0, 2)), goal=[0.0, 0.0, 2.0]))
    assert not corner and bound == P.d_m / 2
    np.testing.assert_allclose(step, [0.0, 0.0, P.leader_speed])
    step, *_ = one(Params(leader_speed=100.0), reading2([], [], goal=[1.0, 0.0]))
    assert step.tolist() == pytest.approx([P.d_m / 2, 0.0])
    for mode in ("strict", "corner", "corner-all", "safe"):
        assert one(Params(bound=mode, gain=3.0), reading2([], []))[0].tolist() == [0.0, 0.0]


@pytest.mark.parametrize("cost", ["gradient", "exact", "farthest"])
def test_corner_follower_modes(cost):
    strict = one(Params(cost=cost, bound="strict"), CORNER_FOLLOWER)
    corner = one(Params(cost=cost, bound="corner"), CORNER_FOLLOWER)
    everyone = one(Params(cost=cost, bound="corner-all"), CORNER_FOLLOWER)
    assert strict[3] and corner[3] and everyone[3]
    assert strict[2] == pytest.approx((P.d_m - 12.5) / 2 - P.margin)
    assert np.linalg.norm(strict[0]) <= strict[2]
    assert corner[2] == math.inf and everyone[2] == math.inf
    np.testing.assert_array_equal(corner[0], corner[1])
    assert np.linalg.norm(corner[0]) > strict[2]


def test_non_corner_follower_is_bounded_in_every_mode():
    reading = reading2([12.0, 12.0, 12.0], [0.0, 120.0, 240.0])
    for mode in ("strict", "corner", "corner-all"):
        step, _, bound, corner = one(Params(bound=mode, gain=1.0), reading)
        assert not corner
        assert bound == pytest.approx((P.d_m - 12.0) / 2 - P.margin)
        assert np.linalg.norm(step) <= bound


def test_corner_leader_modes():
    reading = reading2([12.5], [0.0], goal=unit(180.0))
    strict = one(Params(bound="strict"), reading)
    corner = one(Params(bound="corner"), reading)
    everyone = one(Params(bound="corner-all"), reading)
    assert corner[3]
    b = (P.d_m - 12.5) / 2 - P.margin
    assert strict[2] == pytest.approx(b) and corner[2] == pytest.approx(b)  # eq. 10 keeps the leader bounded
    assert np.linalg.norm(corner[0]) == pytest.approx(b)
    assert everyone[2] == math.inf  # 'corner-all': eq. 10 literally
    np.testing.assert_allclose(everyone[0], P.leader_speed * unit(180.0))


@pytest.mark.parametrize("mode", ["strict", "corner", "corner-all"])
def test_v_max_caps_after_the_bound(mode):
    params = Params(bound=mode, gain=1.0, v_max=0.05)
    for reading in (
        CORNER_FOLLOWER,
        reading2([9.0, 9.0, 9.0], [0.0, 120.0, 270.0]),
        reading2([12.5], [0.0], goal=unit(90.0)),
    ):
        step, _, bound, _ = one(params, reading)
        assert np.linalg.norm(step) == pytest.approx(0.05)
        assert np.linalg.norm(step) <= min(0.05, bound)


def test_decisions_are_frozen_rows():
    d = law.steer(P, Readings.concat([CORNER_FOLLOWER, NOT_A_CORNER], 2))
    assert d.steps.shape == d.desired.shape == (2, 2) and d.bounds.shape == d.corners.shape == (2,)
    assert d.corners.tolist() == [False, False]  # not asked for, not needed by 'strict'
    assert law.steer(P, CORNER_FOLLOWER, corners=True).corners.tolist() == [True]
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.bounds = np.zeros(2)


def test_an_empty_batch():
    for dim in (2, 3):
        d = law.steer(P, Readings.concat([], dim))
        assert d.steps.shape == (0, dim) and d.bounds.shape == (0,)
        assert law.admissible(P, Readings.concat([], dim), np.zeros((0, dim))).shape == (0,)


@settings(max_examples=40, deadline=None)
@given(data=st.data(), dim=st.sampled_from([2, 3]))
def test_other_modes_are_limit_of_desired_by_bound_then_v_max(data, dim):
    p = data.draw(params(bounds=("strict", "corner", "corner-all")))
    readings = data.draw(batches(dim, most=6, size=6))
    d = law.steer(p, readings)
    expected = limit(d.desired, d.bounds)
    if p.v_max is not None:
        expected = limit(expected, p.v_max)
    assert d.steps.tobytes() == expected.tobytes()
    assert law.admissible(p, readings, d.steps, tolerance=0.0).all()
