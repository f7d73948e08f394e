"""agents.batch steers many readings at once and each exactly as if alone: the conformance check
on random batches (2D/3D, every mode and cost, leaders, empty and malformed readings), the 3D
corner screen against the cone program, the agent's Controllers and the simulator's path."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from agents.batch import (
    SCREEN_BATCH,
    Layout,
    bounds_batch,
    bounds_rows,
    corners_of,
    limit_rows,
    norms,
    steer_batch,
    steer_rows,
    steps_batch,
)
from agents.steering import CORNER_SLACK, apex_angle, directions, limit, steer
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import readings
from world.model import initial, observation, setup, transition

from agents.controller import Controller, Controllers
from tether.conformance import check_batch_equivalence
from tether.errors import WireError
from tether.params import BOUND_MODES, COSTS, Params
from tether.scenario import resolve
from tether.sim import steps_of
from tether.wire import Command, Reading, Rejection
from tether.wire.batch import decode_readings

P = Params()
PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def malformed(draw, dim: int) -> Reading:
    good = draw(readings(dim))
    kind = draw(st.sampled_from(["nan-range", "inf-bearing", "negative", "rows", "goal-shape", "goal-nan", "dim"]))
    ranges, bearings = np.array(good.ranges, dtype=float), np.array(good.bearings, dtype=float)
    if len(ranges) == 0 or kind in ("rows", "goal-shape", "goal-nan", "dim"):
        ranges, bearings = np.append(ranges, 5.0), np.vstack([bearings, np.full((1, dim - 1), 0.5)])
    goal = good.goal
    if kind == "nan-range":
        ranges[-1] = math.nan
    elif kind == "inf-bearing":
        bearings[0, -1] = math.inf
    elif kind == "negative":
        ranges[0] = -1e-9
    elif kind == "rows":
        bearings = bearings[:-1]
    elif kind == "goal-shape":
        goal = np.ones(dim + 1)
    elif kind == "goal-nan":
        goal = np.full(dim, math.nan)
    return Reading(good.tick, 4 if kind == "dim" else dim, ranges, bearings, goal)


def batches(dims=(2, 3), most: int = 8, size: int = 12, bad: bool = True):
    one = st.one_of(*[readings(d, most) for d in dims])
    if bad:
        one = st.one_of(one, one, one, one, *[malformed(d) for d in dims])
    return st.lists(one, min_size=0, max_size=size)


MODE_PARAMS = st.builds(
    lambda mode, v_max, gain, angle, speed: Params(
        bound=mode, v_max=v_max, gain=gain, angle_error_deg=angle, leader_speed=speed
    ),
    st.sampled_from(BOUND_MODES),
    st.one_of(st.none(), st.floats(0.01, 2.0)),
    st.sampled_from([0.07, 0.5, 3.0]),
    st.sampled_from([0.0, 12.0, 45.0]),
    st.sampled_from([0.3, 3.0, 30.0]),
)


# ---------------------------------------------------------------- the conformance check on random batches


@PROPERTY
@given(params=MODE_PARAMS, batch=batches(), seed=st.integers(0, 1000))
def test_gradient_batches_are_steered_as_each_reading_alone(params, batch, seed):
    check_batch_equivalence(params, batch, seed)


@pytest.mark.parametrize("cost", [c for c in COSTS if c != "gradient"])
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params=MODE_PARAMS, batch=batches(most=5, size=6), seed=st.integers(0, 1000))
def test_exact_and_farthest_batches_are_steered_as_each_reading_alone(cost, params, batch, seed):
    params = Params(**{**params.to_dict(), "cost": cost})
    check_batch_equivalence(params, batch, seed)


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_corner_heavy_batches_in_one_dimension(dim, data):
    params = data.draw(MODE_PARAMS)
    batch = data.draw(st.lists(readings(dim, most=12, clustered=True), min_size=1, max_size=10))
    check_batch_equivalence(params, batch)


def test_empty_batch_and_batch_of_one():
    assert steer_batch(P, []) == [] and steps_batch(P, []) == []
    reading = Reading(3, 2, np.array([12.0, 9.0]), np.array([[0.3], [2.0]]))
    alone, [together] = steer(P, reading), steer_batch(P, [reading])
    assert alone.step.tobytes() == together.step.tobytes() and alone.bound == together.bound


def test_a_malformed_reading_rejects_only_its_robot():
    good = [
        Reading(0, 2, np.array([10.0, 7.0]), np.array([[0.1], [2.5]])),
        Reading(0, 3, np.array([11.0]), np.array([[0.4, 1.0]]), goal=np.array([0.0, 0.0, 1.0])),
        Reading(0, 2, np.zeros(0), np.zeros((0, 1))),
    ]
    bad = [
        Reading(0, 2, np.array([1.0, math.nan]), np.zeros((2, 1))),
        Reading(0, 2, np.array([-1.0]), np.zeros((1, 1))),
        Reading(0, 2, np.array([1.0]), np.zeros((2, 1))),
        Reading(0, 2, np.array([1.0]), np.zeros((1, 1)), goal=np.ones(3)),
        Reading(0, 3, np.array([1.0]), np.zeros((1, 2)), goal=np.array([0.0, math.inf, 0.0])),
        Reading(0, 5, np.array([1.0]), np.zeros((1, 4))),
    ]
    reasons = [
        Rejection.NON_FINITE,
        Rejection.SCHEMA,
        Rejection.SCHEMA,
        Rejection.SCHEMA,
        Rejection.NON_FINITE,
        Rejection.SCHEMA,
    ]
    mixed = [good[0], bad[0], bad[1], good[1], bad[2], bad[3], bad[4], good[2], bad[5]]
    results = steer_batch(P, mixed)
    for reading, result in zip(mixed, results):
        if any(reading is g for g in good):
            assert result.step.tobytes() == steer(P, reading).step.tobytes()
        else:
            assert isinstance(result, WireError)
            assert result.reason == reasons[[b is reading for b in bad].index(True)]
            with pytest.raises(WireError) as caught:
                steer(P, reading)
            assert (caught.value.reason, caught.value.detail) == (result.reason, result.detail)
    check_batch_equivalence(P, mixed)


def test_nan_wins_over_a_negative_range_and_over_a_bad_goal_as_in_steer():
    reading = Reading(0, 2, np.array([-1.0, math.nan]), np.zeros((2, 1)), goal=np.ones(3))
    [result] = steer_batch(P, [reading])
    assert result.reason == Rejection.NON_FINITE
    reading = Reading(0, 2, np.array([-1.0]), np.zeros((1, 1)), goal=np.ones(3))
    assert steer_batch(P, [reading])[0].detail == "negative range"


def test_a_large_mixed_batch():
    rng = np.random.default_rng(7)
    batch = []
    for k in range(300):
        dim = 2 + k % 2
        m = int(rng.integers(0, 15))
        bearings = rng.uniform(-math.pi, math.pi, (m, dim - 1))
        if dim == 3:
            bearings[:, 1] = rng.uniform(0.0, math.pi, m)
        if k % 5 == 0:
            bearings = bearings[:1] + 0.1 * (bearings - bearings[:1])
        goal = np.eye(dim)[0] if k % 17 == 0 else None
        batch.append(Reading(k, dim, rng.uniform(0.0, P.d_max, m), bearings, goal))
    for mode in BOUND_MODES:
        check_batch_equivalence(Params(bound=mode, gain=0.5, v_max=0.4 if mode == "strict" else None), batch)


# ---------------------------------------------------------------- pieces


def test_limit_rows_is_limit_row_by_row():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(200, 3)) * rng.choice([1e-3, 1.0, 1e3], size=(200, 1))
    lengths = rng.choice([0.0, 0.01, 0.5, 1.0, 2.0, math.inf], size=200)
    rows = limit_rows(v, lengths)
    for row, vector, length in zip(rows, v, lengths):
        assert row.tobytes() == limit(vector, length).tobytes()
        assert norms(row[None])[0] <= length  # the norm steering uses, √((x² + y²) + z²)


def _units3(rng, count, axis, half):
    """`count` unit directions within `half` of `axis` (some on its rim)."""
    axis = axis / np.linalg.norm(axis)
    e1 = np.cross(axis, [0.3, 0.5, 0.7])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    angle = half * np.where(rng.random(count) < 0.5, 1.0, rng.random(count))
    t = rng.uniform(0, 2 * np.pi, count)
    return np.cos(angle)[:, None] * axis + np.sin(angle)[:, None] * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)


@pytest.mark.parametrize("deg", [0.0, 12.0, 45.0, 89.0])
def test_3d_corner_screen_agrees_with_the_cone_program(deg):
    """corners_of decides 3D corners by a pairwise screen and the cone program of apex_angle for
    the rest; the answer must equal apex_angle < 180° − Δθ (by CORNER_SLACK) on every segment,
    including cones right at the threshold and sets spanning more than a hemisphere."""
    params = Params(angle_error_deg=deg)
    threshold = math.pi - params.angle_error - CORNER_SLACK
    rng = np.random.default_rng(int(deg))
    sets = []
    for _ in range(300):
        count = int(rng.integers(1, 9))
        half = threshold / 2 + rng.choice([-0.3, -1e-6, -1e-10, 0.0, 1e-10, 1e-6, 0.3, 1.0])
        sets.append(_units3(rng, count, rng.normal(size=3), max(half, 0.0)) * rng.uniform(0.5, 12.0))
    sets.append(np.zeros((1, 3)))
    sets.append(np.vstack([np.eye(3), np.zeros((1, 3))]))
    layout = Layout([len(s) for s in sets])
    flags = corners_of(layout, np.vstack(sets), params)
    expected = [apex_angle(s) < threshold for s in sets]
    assert flags.tolist() == expected
    assert 0 < sum(expected) < len(expected) - 2  # both answers were exercised


def test_2d_corners_equal_apex_angle():
    rng = np.random.default_rng(5)
    sets = [
        directions(rng.uniform(-math.pi, math.pi, int(rng.integers(1, 7))) * rng.choice([0.1, 1.0]), 2)
        for _ in range(300)
    ]
    layout = Layout([len(s) for s in sets])
    threshold = math.pi - P.angle_error - CORNER_SLACK
    assert corners_of(layout, np.vstack(sets), P).tolist() == [apex_angle(s) < threshold for s in sets]


# ---------------------------------------------------------------- an agent's controllers


def _payload(tick, ranges, bearings, goal=None) -> bytes:
    return Reading(
        tick,
        2,
        np.asarray(ranges, float),
        np.asarray(bearings, float).reshape(-1, 1),
        None if goal is None else np.asarray(goal, float),
    ).encode()


def test_controllers_steer_many_readings_as_each_controller_alone():
    controllers, alone = Controllers(P, "a1", 2), {}
    for rid in ("r0", "r1", "r2"):
        controllers.add(rid)
        alone[rid] = Controller(P, "a1", 2)
    items = [
        ("r0", _payload(0, [10.0, 12.0], [0.1, 1.2])),
        ("r1", _payload(0, [], [])),
        ("r2", _payload(0, [12.5], [2.0], goal=[0.0, 1.0])),
        ("r0", _payload(1, [9.0], [0.5])),
        ("r1", _payload(0, [9.0], [0.5])),
        ("r2", b"\x93junk"),
        ("r9", _payload(0, [9.0], [0.5])),
        ("r1", _payload(1, [np.nan], [0.5])),
    ]
    results = controllers.handle_many(items)
    assert [rid for rid, _ in results] == [rid for rid, _ in items]
    reasons = []
    for (rid, payload), (_, result) in zip(items, results):
        if rid not in alone:
            assert isinstance(result, WireError) and result.reason == Rejection.UNKNOWN_ROBOT
            continue
        try:
            expected = alone[rid].handle(payload)
        except WireError as exc:
            assert isinstance(result, WireError) and result.reason == exc.reason
            reasons.append(exc.reason)
            continue
        assert isinstance(result, Command)
        assert (result.tick, result.agent, result.step.tobytes()) == (
            expected.tick,
            expected.agent,
            expected.step.tobytes(),
        )
    assert reasons == [Rejection.WRONG_TICK, Rejection.UNDECODABLE, Rejection.NON_FINITE]
    assert controllers.by_robot["r0"].last_tick == 1


def test_controllers_serve_an_overridden_handle_one_by_one():
    class Doubling(Controller):
        def handle(self, payload: bytes) -> Command:
            command = super().handle(payload)
            return Command(command.tick, command.step * 2.0, command.agent)

    controllers = Controllers(P, "a1", 2, Doubling)
    controllers.add("r0")
    payload = _payload(4, [10.0, 12.0], [0.1, 1.2])
    [(_, command)] = controllers.handle_many([("r0", payload)])
    np.testing.assert_array_equal(command.step, 2.0 * Controller(P, "a1", 2).handle(payload).step)


# ---------------------------------------------------------------- the simulator's path


EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "scenarios"


@pytest.mark.parametrize(
    "name", ["paper", "paper-3d", "deadlock", str(EXAMPLES / "exact.toml"), str(EXAMPLES / "small-3d.toml")]
)
def test_simulator_steps_equal_steering_each_reading_alone(name):
    scenario = resolve(name)
    world = setup(scenario, 4)
    state = initial(scenario, world)
    for _ in range(5):
        sensed = observation(world, state)
        steps, corners = steps_of(world.params, sensed, state, world.leader)
        decisions = [steer(world.params, sensed.reading(i, state.tick, world.leader)) for i in range(scenario.robots)]
        assert steps.tobytes() == np.stack([d.step for d in decisions]).tobytes()
        assert corners == sum(d.corner for d in decisions)
        state = transition(world, state, steps)


def test_steer_rows_rejects_a_malformed_row():
    with pytest.raises(WireError):
        steer_rows(P, 2, [1, 1], np.array([1.0, -2.0]), np.zeros((2, 1)))
    with pytest.raises(ValueError):
        steer_rows(P, 2, [3], np.array([1.0]), np.zeros((1, 1)))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), deg=st.sampled_from([0.0, 1.0, 12.0, 45.0]))
def test_3d_batches_large_enough_for_the_corner_screen(data, deg):
    """SCREEN_BATCH or more undecided 3D readings: the screen runs, and every answer stays the cone program's."""
    params = Params(bound="corner", angle_error_deg=deg)
    batch = data.draw(st.lists(readings(3, most=10), min_size=SCREEN_BATCH + 1, max_size=SCREEN_BATCH + 12))
    decisions = steer_batch(params, batch)
    threshold = math.pi - params.angle_error - CORNER_SLACK
    for reading, decision in zip(batch, decisions):
        x = directions(reading.bearings, 3)
        assert decision.corner == (len(x) > 0 and apex_angle(x) < threshold)
    check_batch_equivalence(params, batch)


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(params=MODE_PARAMS, batch=batches())
def test_controllers_on_the_wire_steer_each_payload_as_its_controller_alone(dim, params, batch):
    """The agent's path (tether.wire.batch rows, agents.batch.steps_rows) against one controller
    per payload: the same rejection reason, or the same step bit for bit."""
    controllers = Controllers(params, "a1", dim)
    items = []
    for k, reading in enumerate(batch):
        controllers.add(f"r{k}")
        items.append((f"r{k}", reading.encode()))
    for (rid, payload), (_, result) in zip(items, controllers.handle_many(items)):
        try:
            expected = Controller(params, "a1", dim).handle(payload)
        except WireError as exc:
            assert isinstance(result, WireError) and (result.reason, result.detail) == (exc.reason, exc.detail)
            continue
        assert isinstance(result, Command), result
        assert (result.tick, result.step.tobytes()) == (expected.tick, expected.step.tobytes())


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(params=MODE_PARAMS.filter(lambda p: p.bound != "safe"), batch=batches(bad=False))
def test_bounds_of_decoded_rows_are_the_batched_bounds_of_the_readings(dim, params, batch):
    """The monitor's screen on decoded rows (bounds_rows) against bounds_batch on the readings."""
    batch = [r for r in batch if r.dim == dim]
    rows = decode_readings([r.encode() for r in batch], dim)
    assert not rows.errors
    bounds, errors = bounds_rows(params, dim, rows.counts, rows.ranges, rows.bearings, rows.leaders)
    assert errors == [None] * len(batch)
    assert bounds.tolist() == bounds_batch(params, batch)


def test_bounds_rows_names_a_malformed_row_and_refuses_safe():
    bounds, errors = bounds_rows(P, 2, [1, 1], np.array([1.0, np.nan]), np.zeros((2, 1)), np.zeros(2, bool))
    assert bounds[0] == bounds_batch(P, [Reading(0, 2, np.array([1.0]), np.zeros((1, 1)))])[0]
    assert np.isnan(bounds[1]) and errors[0] is None and errors[1].reason == Rejection.NON_FINITE
    with pytest.raises(ValueError):
        bounds_rows(Params(bound="safe"), 2, [1], np.array([1.0]), np.zeros((1, 1)), np.zeros(1, bool))
