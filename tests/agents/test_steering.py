"""Pins the closed forms of agents.steering (paper §III-§V) and runs the steering contract on random readings."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from agents.steering import (
    Decision,
    apex_angle,
    bound,
    bound_for,
    directions,
    exact_target,
    farthest_target,
    gradient_step,
    is_corner,
    leader_step,
    limit,
    relative_positions,
    spacing_cost,
    steer,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import readings as random_readings

import tether.conformance as conformance
from tether.conformance import check_steering_contract
from tether.errors import WireError
from tether.params import Params
from tether.wire.messages import Reading

P = Params()
D0 = P.d0


def reading2(ranges, degrees, goal=None, tick=0) -> Reading:
    return Reading(
        tick,
        2,
        np.asarray(ranges, float),
        np.radians(np.asarray(degrees, float)).reshape(-1, 1),
        None if goal is None else np.asarray(goal, float),
    )


def reading3(ranges, angles, goal=None) -> Reading:
    return Reading(
        0,
        3,
        np.asarray(ranges, float),
        np.asarray(angles, float).reshape(-1, 2),
        None if goal is None else np.asarray(goal, float),
    )


def reading_of(x: np.ndarray, goal=None) -> Reading:
    """The exact reading of body-frame positions x (M, dim)."""
    x = np.asarray(x, float)
    r = np.linalg.norm(x, axis=1)
    if x.shape[1] == 2:
        bearings = np.arctan2(x[:, 1], x[:, 0])[:, None]
    else:
        bearings = np.stack(
            [np.arctan2(x[:, 1], x[:, 0]), np.arccos(np.clip(x[:, 2] / np.where(r > 0, r, 1), -1, 1))], 1
        )
    return Reading(0, x.shape[1], r, bearings, None if goal is None else np.asarray(goal, float))


def unit(deg: float) -> np.ndarray:
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])


# ---------------------------------------------------------------- geometry of readings


def test_relative_positions_2d_and_3d():
    x = relative_positions(reading2([2.0, 3.0], [0.0, 90.0]))
    np.testing.assert_allclose(x, [[2, 0], [0, 3]], atol=1e-15)
    # 3D columns are [azimuth φ, zenith θ]: direction (sinθ cosφ, sinθ sinφ, cosθ)
    x = relative_positions(reading3([2.0, 5.0, 1.0], [[0.0, math.pi / 2], [math.pi / 2, math.pi / 2], [1.0, 0.0]]))
    np.testing.assert_allclose(x, [[2, 0, 0], [0, 5, 0], [0, 0, 1]], atol=1e-15)
    assert relative_positions(reading2([], [])).shape == (0, 2)


def test_malformed_readings_are_rejected():
    with pytest.raises(WireError):
        steer(P, Reading(0, 2, np.array([1.0, np.nan]), np.zeros((2, 1))))
    with pytest.raises(WireError):
        steer(P, Reading(0, 2, np.array([1.0]), np.zeros((2, 1))))
    with pytest.raises(WireError):
        steer(P, Reading(0, 2, np.array([-1.0]), np.zeros((1, 1))))
    with pytest.raises(WireError):
        steer(P, Reading(0, 2, np.array([1.0]), np.zeros((1, 1)), goal=np.ones(3)))


# ---------------------------------------------------------------- eq. 14


def test_gradient_step_is_eq_14():
    x = np.array([[10.0, 0.0], [0.0, -4.0]])
    v = gradient_step(x, np.array([10.0, 4.0]), P)
    np.testing.assert_allclose(v, 2 * P.gain * np.array([10 - D0, -(4 - D0)]))


def test_gradient_step_at_zero_range_uses_the_bearing_or_nothing():
    x = np.zeros((1, 2))
    np.testing.assert_array_equal(gradient_step(x, np.zeros(1), P), [0.0, 0.0])
    v = gradient_step(x, np.zeros(1), P, directions=np.array([[0.0, 1.0]]))
    np.testing.assert_allclose(v, [0.0, -2 * P.gain * D0])
    decision = steer(P, reading2([0.0], [90.0]))  # steer passes the measured bearing
    np.testing.assert_allclose(decision.desired, [0.0, -2 * P.gain * D0], atol=1e-15)


# ---------------------------------------------------------------- exact minimiser of (4)


@pytest.mark.parametrize("distance", [12.0, 3.0, D0])
def test_exact_one_neighbour_moves_along_the_line_to_d0(distance):
    x = np.array([distance * unit(30.0)])
    target = exact_target(x, P)
    np.testing.assert_allclose(target, (distance - D0) * unit(30.0), atol=1e-12)
    assert np.linalg.norm(target - x[0]) == pytest.approx(D0)
    x3 = np.array([[0.0, 0.0, distance]])
    np.testing.assert_allclose(exact_target(x3, P), [0.0, 0.0, distance - D0], atol=1e-12)


@pytest.mark.parametrize("half", [D0, D0 + 2.0])
@pytest.mark.parametrize("dim", [2, 3])
def test_exact_two_neighbours_at_least_2d0_apart_is_the_midpoint(half, dim):
    p = np.zeros(dim)
    p[0], p[1] = -half, 3.0
    q = p.copy()
    q[0] = half
    target = exact_target(np.array([p, q]), P)
    np.testing.assert_allclose(target, (p + q) / 2, atol=1e-12)


def test_exact_two_close_neighbours_2d_nearest_symmetric_point():
    x = np.array([[-3.0, 5.0], [3.0, 5.0]])
    height = math.sqrt(D0**2 - 9.0)
    np.testing.assert_allclose(exact_target(x, P), [0.0, 5.0 - height], atol=1e-12)
    np.testing.assert_allclose(exact_target(x[::-1], P), [0.0, 5.0 - height], atol=1e-12)
    below = np.array([[-3.0, -5.0], [3.0, -5.0]])
    np.testing.assert_allclose(exact_target(below, P), [0.0, -5.0 + height], atol=1e-12)
    assert spacing_cost(exact_target(x, P), x, P) == pytest.approx(0.0, abs=1e-20)


def test_exact_two_close_neighbours_3d_nearest_point_of_the_circle():
    p, q = np.array([1.0, -2.0, 4.0]), np.array([5.0, 1.0, 6.0])
    target = exact_target(np.array([p, q]), P)
    mid, axis = (p + q) / 2, (q - p) / np.linalg.norm(q - p)
    radius = math.sqrt(D0**2 - (np.linalg.norm(q - p) / 2) ** 2)
    assert np.linalg.norm(target - p) == pytest.approx(D0)
    assert np.linalg.norm(target - q) == pytest.approx(D0)
    assert (target - mid) @ axis == pytest.approx(0.0, abs=1e-12)
    # nearest to the robot among a dense sampling of the circle
    e1 = np.cross(axis, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    t = np.linspace(0, 2 * np.pi, 20001)
    circle = mid + radius * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
    assert np.linalg.norm(target) <= np.linalg.norm(circle, axis=1).min() + 1e-9


def test_exact_two_close_neighbours_3d_robot_on_the_axis_is_deterministic():
    x = np.array([[-3.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    target = exact_target(x, P)
    assert target[0] == pytest.approx(0.0, abs=1e-12)
    assert np.linalg.norm(target) == pytest.approx(math.sqrt(D0**2 - 9.0))
    assert exact_target(x[::-1], P).tobytes() == target.tobytes()


def test_exact_three_neighbours_at_d0_from_a_known_point_2d():
    centre = np.array([1.5, -2.0])
    x = centre + D0 * np.stack([unit(a) for a in (10.0, 130.0, 250.0)])
    target = exact_target(x, P)
    np.testing.assert_allclose(target, centre, atol=1e-8)
    assert spacing_cost(target, x, P) == pytest.approx(0.0, abs=1e-14)


def test_exact_four_neighbours_at_d0_from_a_known_point_3d():
    centre = np.array([2.0, -1.0, 0.5])
    corners = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / math.sqrt(3)
    x = centre + D0 * corners
    target = exact_target(x, P)
    np.testing.assert_allclose(target, centre, atol=1e-8)
    assert spacing_cost(target, x, P) == pytest.approx(0.0, abs=1e-14)


def test_exact_three_neighbours_beats_a_grid():
    x = np.array([[4.0, 9.0], [-11.0, 2.0], [3.0, -6.0], [12.0, 1.0]])
    target = exact_target(x, P)
    grid = np.mgrid[-30:30:0.2, -30:30:0.2].reshape(2, -1).T
    costs = ((np.linalg.norm(grid[:, None] - x[None], axis=2) - D0) ** 2).sum(axis=1)
    assert spacing_cost(target, x, P) <= costs.min() + 1e-9
    assert exact_target(x[[2, 0, 3, 1]], P).tobytes() == target.tobytes()


def test_exact_symmetric_tie_goes_to_the_nearest_minimum():
    # three collinear neighbours: two mirror minima; the robot sits off the line on one side
    x = np.array([[-6.0, 2.0], [0.0, 2.0], [6.0, 2.0]])
    target = exact_target(x, P)
    mirror = target * np.array([1.0, -1.0]) + np.array([0.0, 4.0])
    assert spacing_cost(target, x, P) == pytest.approx(spacing_cost(mirror, x, P))
    assert np.linalg.norm(target) < np.linalg.norm(mirror)


# ---------------------------------------------------------------- smallest enclosing ball


def test_farthest_known_circles():
    acute = np.array([[0.0, 0.0], [4.0, 0.0], [2.0, 3.0]])
    centre = farthest_target(acute)
    radii = np.linalg.norm(acute - centre, axis=1)
    np.testing.assert_allclose(radii, radii[0])
    obtuse = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 1.0]])
    np.testing.assert_allclose(farthest_target(obtuse), [5.0, 0.0], atol=1e-12)
    collinear = np.array([[1.0, 1.0], [3.0, 3.0], [2.0, 2.0], [-1.0, -1.0], [3.0, 3.0]])
    np.testing.assert_allclose(farthest_target(collinear), [1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(farthest_target(np.array([[2.0, -1.0]] * 3)), [2.0, -1.0])
    assert farthest_target(np.zeros((0, 2))).tolist() == [0.0, 0.0]


def test_farthest_known_spheres():
    corners = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) + [3.0, 0.0, -2.0]
    inner = np.array([[3.0, 0.0, -2.0], [3.5, 0.2, -1.9]])
    np.testing.assert_allclose(farthest_target(np.vstack([corners, inner])), [3.0, 0.0, -2.0], atol=1e-12)
    collinear = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [2.0, 4.0, 6.0]])
    np.testing.assert_allclose(farthest_target(collinear), [1.0, 2.0, 3.0], atol=1e-12)
    square = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [2, 2, 0], [1, 1, 0]], float)  # coplanar, cocircular
    np.testing.assert_allclose(farthest_target(square), [1.0, 1.0, 0.0], atol=1e-12)


def _brute_ball_radius(points: np.ndarray) -> float:
    best = math.inf
    for size in range(1, points.shape[1] + 2):
        for subset in itertools.combinations(range(len(points)), size):
            support = points[list(subset)]
            span = support[1:] - support[0]
            if size > 1 and np.linalg.matrix_rank(span, tol=1e-9) < size - 1:
                continue
            if size == 1:
                centre = support[0]
            else:
                gram = span @ span.T
                centre = support[0] + np.linalg.solve(2 * gram, np.diag(gram)) @ span
            radius = np.linalg.norm(support - centre, axis=1).max()
            if np.linalg.norm(points - centre, axis=1).max() <= radius + 1e-9:
                best = min(best, radius)
    return best


@settings(max_examples=60, deadline=None)
@given(
    st.integers(2, 3).flatmap(
        lambda dim: st.lists(
            st.lists(st.integers(-4, 4).map(float), min_size=dim, max_size=dim), min_size=1, max_size=7
        )
    )
)
def test_farthest_matches_brute_force_on_degenerate_grids(rows):
    points = np.array(rows)
    centre = farthest_target(points)
    radius = np.linalg.norm(points - centre, axis=1).max()
    assert radius <= _brute_ball_radius(np.unique(points, axis=0)) + 1e-9


# ---------------------------------------------------------------- corners (Definition 4, eq. 9)


def test_corner_2d_wraps_around_pi():
    x = np.stack([unit(170.0), unit(-170.0)])
    assert apex_angle(x) == pytest.approx(math.radians(20.0))
    assert is_corner(x, P)
    wide = np.stack([unit(100.0), unit(170.0), unit(-170.0), unit(-100.0)])
    assert apex_angle(wide) == pytest.approx(math.radians(160.0))
    assert is_corner(wide, P)


def test_corner_2d_threshold():
    threshold = 180.0 - P.angle_error_deg
    assert not is_corner(np.stack([unit(0.0), unit(threshold)]), P)  # exactly at 180° − Δθ
    assert is_corner(np.stack([unit(0.0), unit(threshold - 1e-6)]), P)
    assert not is_corner(np.stack([unit(0.0), unit(threshold + 1.0)]), P)
    assert not is_corner(np.stack([unit(a) for a in (0.0, 120.0, 240.0)]), P)
    assert not is_corner(np.stack([unit(-80.0), unit(80.0), unit(175.0)]), P)  # 80..-80 through 175 spans 200°


def test_corner_single_and_none():
    assert is_corner(np.array([[3.0, -4.0]]), P)
    assert is_corner(np.array([[0.0, 0.0, -2.0]]), P)
    assert not is_corner(np.zeros((0, 2)), P)
    assert not is_corner(np.zeros((0, 3)), P)


def _cone(axis: np.ndarray, half: float, count: int = 5) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    e1 = np.cross(axis, [0.3, 0.5, 0.7])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    t = np.linspace(0, 2 * np.pi, count, endpoint=False) + 0.1
    return math.cos(half) * axis + math.sin(half) * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)


def test_corner_3d_cone():
    axis = np.array([1.0, -2.0, 0.5])
    narrow = np.vstack([_cone(axis, math.radians(40.0)), 0.5 * axis / np.linalg.norm(axis)])
    assert apex_angle(narrow * 7.0) == pytest.approx(math.radians(80.0), abs=1e-9)
    assert is_corner(narrow, P)
    edge = _cone(axis, math.radians((180.0 - P.angle_error_deg) / 2 - 0.01))
    assert is_corner(edge, P)
    past = _cone(axis, math.radians((180.0 - P.angle_error_deg) / 2 + 0.01))
    assert not is_corner(past, P)
    assert not is_corner(np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]), P)
    assert not is_corner(np.vstack([np.eye(3), -np.ones((1, 3))]), P)
    assert apex_angle(np.eye(3)) == pytest.approx(2 * math.acos(1 / math.sqrt(3)))


@settings(max_examples=80, deadline=None)
@given(st.lists(st.floats(-math.pi, math.pi), min_size=1, max_size=6))
def test_corner_3d_agrees_with_2d_in_a_plane(angles):
    flat = directions(np.array(angles), 2)
    apex2 = apex_angle(flat)
    apex3 = apex_angle(np.hstack([flat, np.zeros((len(flat), 1))]))
    if apex2 < math.pi - 1e-6:
        assert apex3 == pytest.approx(apex2, abs=1e-7)
    else:
        assert apex3 >= math.pi - 1e-6


# ---------------------------------------------------------------- bound (eq. 3) and modes (eq. 10)


def test_bound_arithmetic():
    assert bound(np.array([3.0, 7.0, 5.0]), P) == pytest.approx((P.d_m - 7.0) / 2 - P.margin)
    assert bound(np.array([P.d_m]), P) == 0.0
    assert bound(np.array([P.d_max + P.range_error]), P) == 0.0
    assert bound(np.zeros(0), P) == P.d_m / 2
    no_margin = Params(margin=0.0)
    assert bound(np.array([4.0]), no_margin) == (no_margin.d_m - 4.0) / 2


def test_limit_scales_to_length():
    np.testing.assert_allclose(limit(np.array([3.0, 4.0]), 1.0), [0.6, 0.8])
    assert np.linalg.norm(limit(np.array([0.1, 0.7]), 0.3)) <= 0.3
    np.testing.assert_array_equal(limit(np.array([3.0, 4.0]), 0.0), [0.0, 0.0])
    np.testing.assert_array_equal(limit(np.array([3.0, 4.0]), math.inf), [3.0, 4.0])
    np.testing.assert_array_equal(limit(np.array([0.3, 0.4]), 1.0), [0.3, 0.4])


def test_steer_scales_the_step_to_the_bound():
    params = Params(gain=1.0)
    reading = reading2([12.0, 12.0, 12.0], [0.0, 120.0, 240.0 + 30.0])  # not a corner
    decision = steer(params, reading)
    b = (params.d_m - 12.0) / 2 - params.margin
    assert decision.bound == pytest.approx(b)
    assert not decision.corner and not decision.leader
    assert np.linalg.norm(decision.desired) > b
    assert np.linalg.norm(decision.step) == pytest.approx(b)
    np.testing.assert_allclose(decision.step / b, decision.desired / np.linalg.norm(decision.desired))


def test_lone_robots():
    follower = steer(P, reading2([], []))
    assert follower.step.tolist() == [0.0, 0.0] and follower.bound == 0.0
    leader = steer(P, reading3([], np.zeros((0, 2)), goal=[0.0, 0.0, 2.0]))
    assert leader.leader and not leader.corner
    assert leader.bound == P.d_m / 2
    np.testing.assert_allclose(leader.step, [0.0, 0.0, P.leader_speed])
    fast = steer(Params(leader_speed=100.0), reading2([], [], goal=[1.0, 0.0]))
    assert fast.step.tolist() == pytest.approx([P.d_m / 2, 0.0])


def test_leader_step_and_leader_ignores_cost():
    np.testing.assert_allclose(leader_step(np.array([3.0, 4.0]), P), [0.18, 0.24])
    assert leader_step(np.zeros(3), P).tolist() == [0.0, 0.0, 0.0]
    reading = reading2([5.0, 6.0], [80.0, 100.0], goal=unit(-90.0))
    for cost in ("gradient", "exact", "farthest"):
        np.testing.assert_allclose(steer(Params(cost=cost), reading).desired, P.leader_speed * unit(-90.0))


CORNER_FOLLOWER = reading2([12.5, 12.0], [10.0, 40.0])  # near d_m, directions 30° apart


@pytest.mark.parametrize("cost", ["gradient", "exact", "farthest"])
def test_corner_follower_modes(cost):
    strict = steer(Params(cost=cost, bound="strict"), CORNER_FOLLOWER)
    corner = steer(Params(cost=cost, bound="corner"), CORNER_FOLLOWER)
    everyone = steer(Params(cost=cost, bound="corner-all"), CORNER_FOLLOWER)
    assert strict.corner and corner.corner
    assert strict.bound == pytest.approx((P.d_m - 12.5) / 2 - P.margin)
    assert np.linalg.norm(strict.step) <= strict.bound
    assert corner.bound == math.inf and everyone.bound == math.inf
    np.testing.assert_array_equal(corner.step, corner.desired)
    assert np.linalg.norm(corner.step) > strict.bound
    assert bound_for(Params(cost=cost, bound="corner"), CORNER_FOLLOWER) == math.inf


def test_non_corner_follower_is_bounded_in_every_mode():
    reading = reading2([12.0, 12.0, 12.0], [0.0, 120.0, 240.0])
    for mode in ("strict", "corner", "corner-all"):
        decision = steer(Params(bound=mode, gain=1.0), reading)
        assert not decision.corner
        assert decision.bound == pytest.approx((P.d_m - 12.0) / 2 - P.margin)


def test_corner_leader_modes():
    reading = reading2([12.5], [0.0], goal=unit(180.0))
    strict = steer(Params(bound="strict"), reading)
    corner = steer(Params(bound="corner"), reading)
    everyone = steer(Params(bound="corner-all"), reading)
    assert corner.leader and corner.corner
    b = (P.d_m - 12.5) / 2 - P.margin
    assert strict.bound == pytest.approx(b) and corner.bound == pytest.approx(b)
    assert np.linalg.norm(corner.step) == pytest.approx(b)
    assert everyone.bound == math.inf
    np.testing.assert_allclose(everyone.step, P.leader_speed * unit(180.0))


@pytest.mark.parametrize("mode", ["strict", "corner", "corner-all"])
def test_v_max_caps_after_the_bound(mode):
    params = Params(bound=mode, gain=1.0, v_max=0.05)
    for reading in (
        CORNER_FOLLOWER,
        reading2([9.0, 9.0, 9.0], [0.0, 120.0, 240.0 + 30.0]),
        reading2([12.5], [0.0], goal=unit(90.0)),
    ):
        decision = steer(params, reading)
        assert np.linalg.norm(decision.step) == pytest.approx(0.05)
        assert np.linalg.norm(decision.step) <= min(0.05, decision.bound)


def test_decision_and_bound_for():
    decision = steer(P, CORNER_FOLLOWER)
    assert isinstance(decision, Decision)
    assert bound_for(P, CORNER_FOLLOWER) == decision.bound
    with pytest.raises(AttributeError):
        decision.bound = 1.0  # frozen


# ---------------------------------------------------------------- the conformance check itself


def test_conformance_catches_broken_steering(monkeypatch):
    reading = reading2([12.0, 12.0, 12.0], [0.0, 120.0, 240.0 + 30.0])
    check_steering_contract(P, reading)

    def over_bound(params, r):
        good = steer(params, r)
        return Decision(good.step * 2 + 1.0, good.desired, good.bound, good.corner, good.leader)

    monkeypatch.setattr(conformance, "steer", over_bound)
    with pytest.raises(AssertionError, match=r"\|step\| <= bound"):
        check_steering_contract(P, reading)

    def order_dependent(params, r):
        good = steer(params, r)
        return Decision(
            limit(good.step + 1e-3 * r.bearings[0, 0], good.bound), good.desired, good.bound, good.corner, good.leader
        )

    monkeypatch.setattr(conformance, "steer", order_dependent)
    with pytest.raises(AssertionError, match="neighbour order"):
        check_steering_contract(P, reading)


# ---------------------------------------------------------------- the contract on random readings


def readings(dim: int):
    return random_readings(dim, most=6, clustered=False)


PARAMS = st.builds(
    lambda mode, v_max, gain, angle: (mode, v_max, gain, angle),
    st.sampled_from(["strict", "corner", "corner-all"]),
    st.one_of(st.none(), st.floats(0.01, 2.0)),
    st.sampled_from([0.07, 0.5, 3.0]),
    st.sampled_from([0.0, 12.0, 45.0]),
)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("cost", ["gradient", "exact", "farthest"])
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_steering_contract_on_random_readings(dim, cost, data):
    mode, v_max, gain, angle = data.draw(PARAMS)
    params = Params(cost=cost, bound=mode, v_max=v_max, gain=gain, angle_error_deg=angle)
    check_steering_contract(params, data.draw(readings(dim)))


@settings(max_examples=40, deadline=None)
@given(readings(2))
def test_exact_target_is_no_worse_than_obvious_points(reading):
    x = relative_positions(reading)
    if len(x) == 0:
        return
    target = exact_target(x, P)
    J = spacing_cost(target, x, P)
    for candidate in (np.zeros(2), x.mean(axis=0), *x):
        assert spacing_cost(candidate, x, P) + 1e-9 >= J
