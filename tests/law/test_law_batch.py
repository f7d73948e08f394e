"""tether.law steers many readings at once and each exactly as if alone: a reading's decision
(step, desired step, bound, corner flag) and audit verdict are the same bit for bit alone, in any
batch, in any order and any split of it, and whatever the order of its own rows; on random
batches of every mode and cost, corner-heavy ones, 3D batches large enough for the corner screen,
a large mixed batch and the world model's own readings. Also: readings that cannot be steered
(NaN, inf, negative ranges, bad shapes) never reach the law."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from law_strategies import batches, params, reading2, reading3

from tether import law
from tether.law import corner
from tether.law.rows import unit_directions
from tether.model import initial, observation, setup, transition
from tether.params import BOUND_MODES, Params
from tether.readings import NEGATIVE, NON_FINITE, Readings, problems
from tether.scenario import resolve

P = Params()
PROPERTY = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "scenarios"


def fields(d) -> tuple[bytes, ...]:
    return d.steps.tobytes(), d.desired.tobytes(), d.bounds.tobytes(), d.corners.tobytes()


def rows_of(d, index) -> tuple[bytes, ...]:
    return d.steps[index].tobytes(), d.desired[index].tobytes(), d.bounds[index].tobytes(), d.corners[index].tobytes()


def shuffled_rows(readings: Readings, rng: np.random.Generator) -> Readings:
    """The same readings, each one's rows listed in another order."""
    order = np.lexsort((rng.random(len(readings.ranges)), readings.owners))
    return Readings(
        readings.dim,
        readings.offsets,
        readings.ranges[order],
        readings.bearings[order],
        readings.goals,
        readings.leaders,
    )


def assert_each_alone(params: Params, readings: Readings, seed: int = 0) -> None:
    """Every decision and verdict of the batch equals the reading's alone, in a permutation, in
    two parts, and with its rows shuffled, bit for bit."""
    rng = np.random.default_rng(seed)
    for flags in (False, True):
        together = law.steer(params, readings, corners=flags)
        assert fields(law.steer(params, readings, corners=flags)) == fields(together), "not deterministic"
        verdicts = law.admissible(params, readings, together.steps * 1.5)
        for b in range(len(readings)):
            one = readings.reading(b)
            alone = law.steer(params, one, corners=flags)
            assert fields(alone) == rows_of(together, slice(b, b + 1)), (b, params)
            assert law.admissible(params, one, together.steps[b : b + 1] * 1.5).tolist() == [verdicts[b]]
        order = rng.permutation(len(readings))
        assert fields(law.steer(params, readings.take(order), corners=flags)) == rows_of(together, order)
        if len(readings) > 1:
            cut = int(rng.integers(1, len(readings)))
            head = law.steer(params, readings.take(np.arange(cut)), corners=flags)
            tail = law.steer(params, readings.take(np.arange(cut, len(readings))), corners=flags)
            assert head.steps.tobytes() + tail.steps.tobytes() == together.steps.tobytes()
            assert head.corners.tobytes() + tail.corners.tobytes() == together.corners.tobytes()
            keep = rng.random(len(readings)) < 0.5
            picked = law.steer(params, readings.select(keep), corners=flags)
            assert fields(picked) == rows_of(together, keep)
        assert fields(law.steer(params, shuffled_rows(readings, rng), corners=flags)) == fields(together)


# ---------------------------------------------------------------- random batches


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data(), seed=st.integers(0, 1000))
def test_gradient_batches_are_steered_as_each_reading_alone(dim, data, seed):
    assert_each_alone(data.draw(params(costs=("gradient",))), data.draw(batches(dim, most=8, size=10)), seed)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("cost", ["exact", "farthest"])
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), seed=st.integers(0, 1000))
def test_exact_and_farthest_batches_are_steered_as_each_reading_alone(dim, cost, data, seed):
    assert_each_alone(data.draw(params(costs=(cost,))), data.draw(batches(dim, most=5, size=5)), seed)


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_corner_heavy_batches(dim, data):
    assert_each_alone(
        data.draw(params(costs=("gradient",))), data.draw(batches(dim, most=12, size=8, min_size=1, clustered=True))
    )


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data(), deg=st.sampled_from([0.0, 1.0, 12.0, 45.0]))
def test_3d_batches_large_enough_for_the_corner_screen(data, deg):
    """Many undecided 3D readings at once: the screen runs on each, and every flag stays the cone
    program's, so every step stays the same as the reading's alone."""
    p = Params(bound="corner", angle_error_deg=deg)
    readings = data.draw(batches(3, most=10, size=42, min_size=33))
    flags = law.steer(p, readings, corners=True).corners
    for b in range(len(readings)):
        one = readings.reading(b)
        units = unit_directions(one.bearings)
        assert bool(flags[b]) == (len(units) > 0 and corner.cone_apex(units) < corner.threshold(p))
    assert_each_alone(p, readings)


def test_empty_batch_and_batch_of_one():
    for dim in (2, 3):
        empty = Readings.concat([], dim)
        for mode in BOUND_MODES:
            d = law.steer(Params(bound=mode), empty, corners=True)
            assert d.steps.shape == (0, dim) and d.corners.shape == (0,)
    reading = reading2([12.0, 9.0], [17.0, 115.0])
    assert fields(law.steer(P, reading)) == fields(law.steer(P, Readings.concat([reading], 2)))


def test_a_large_mixed_batch():
    rng = np.random.default_rng(7)
    for dim in (2, 3):
        parts = []
        for k in range(150):
            m = int(rng.integers(0, 15))
            bearings = rng.uniform(-math.pi, math.pi, (m, dim - 1))
            if dim == 3:
                bearings[:, 1] = rng.uniform(0.0, math.pi, m)
            if k % 5 == 0:
                bearings = bearings[:1] + 0.1 * (bearings - bearings[:1])
            goal = np.eye(dim)[0] if k % 17 == 0 else None
            parts.append(Readings.one(rng.uniform(0.0, P.d_max, m), bearings, goal, dim=dim))
        readings = Readings.concat(parts, dim)
        for mode in BOUND_MODES:
            assert_each_alone(Params(bound=mode, gain=0.5, v_max=0.4 if mode == "strict" else None), readings, seed=dim)


# ---------------------------------------------------------------- the world's readings


@pytest.mark.parametrize(
    "name", ["paper", "paper-3d", "deadlock", str(EXAMPLES / "exact.toml"), str(EXAMPLES / "small-3d.toml")]
)
def test_the_world_model_s_readings_are_steered_as_each_alone(name):
    scenario = resolve(name)
    world = setup(scenario, 4)
    state = initial(scenario, world)
    for tick in range(4):
        readings = observation(world, state).readings
        assert len(readings) == scenario.robots
        if tick == 0:
            assert_each_alone(world.params, readings, seed=tick)
        d = law.steer(world.params, readings)
        steps = np.stack([law.steer(world.params, readings.reading(i)).steps[0] for i in range(len(readings))])
        assert d.steps.tobytes() == steps.tobytes()
        state = transition(world, state, d.steps)


# ---------------------------------------------------------------- readings the law never sees


def test_malformed_readings_are_rejected_where_they_enter():
    with pytest.raises(ValueError, match="NaN"):
        Readings.one([1.0, math.nan], np.zeros((2, 1)), dim=2)
    with pytest.raises(ValueError, match="NaN"):
        Readings.one([1.0], [[0.0, math.inf]], dim=3)
    with pytest.raises(ValueError, match="negative"):
        Readings.one([-1e-9], np.zeros((1, 1)), dim=2)
    with pytest.raises(ValueError):
        Readings.one([1.0], np.zeros((2, 1)), dim=2)  # rows
    with pytest.raises(ValueError):
        Readings.one([1.0], np.zeros((1, 1)), goal=np.ones(3), dim=2)  # goal shape
    with pytest.raises(ValueError, match="NaN"):
        Readings.one([1.0], np.zeros((1, 2)), goal=[0.0, math.nan, 0.0], dim=3)
    with pytest.raises(ValueError):
        Readings.one([1.0], np.zeros((1, 4)), dim=5)
    with pytest.raises(ValueError):
        Readings(2, np.array([0, 2]), np.zeros(1), np.zeros((1, 1)), np.zeros((1, 2)), np.zeros(1, bool))  # offsets


def test_problems_name_each_reading_nan_before_negative():
    offsets = np.array([0, 2, 3, 4, 4])
    ranges = np.array([-1.0, math.nan, -2.0, 5.0])
    bearings = np.zeros((4, 1))
    goals = np.zeros((4, 2))
    goals[3] = [math.inf, 0.0]
    assert problems(offsets, ranges, bearings, goals) == [NON_FINITE, NEGATIVE, None, NON_FINITE]
    assert problems(offsets, np.abs(np.nan_to_num(ranges)), bearings, np.zeros((4, 2))) == [None] * 4


def test_readings_select_take_and_reading_are_consistent():
    parts = [reading2([1.0, 2.0], [0.0, 1.0]), reading2([], [], goal=[0.0, 1.0]), reading2([5.0], [2.0])]
    readings = Readings.concat(parts, 2)
    assert len(readings) == 3 and readings.counts.tolist() == [2, 0, 1]
    for b, part in enumerate(parts):
        one = readings.reading(b)
        assert one.ranges.tolist() == part.ranges.tolist() and one.leaders.tolist() == part.leaders.tolist()
    taken = readings.take([2, 0])
    assert taken.ranges.tolist() == [5.0, 1.0, 2.0] and taken.counts.tolist() == [1, 2]
    assert readings.select(np.array([False, True, True])).leaders.tolist() == [True, False]
    assert len(Readings.concat([], 3)) == 0 and reading3([], np.zeros((0, 2))).dim == 3
