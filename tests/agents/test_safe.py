"""Bound mode 'safe' (docs/safe-bound.md): the error bound of a measured position (eq. S1, S2),
the α arithmetic of the ball-or-disk rule on hand-made readings, the audit predicate, and
Theorem 1 for 'safe' (and 'strict') as a property with every sensing error at its bound."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from agents.steering import (
    admissible,
    bound_for,
    chord_bound,
    directions,
    limit,
    position_error,
    safe_radii,
    steer,
)
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tether import geometry
from tether.conformance import check_links_kept, check_steering_contract
from tether.params import BOUND_MODES, Params
from tether.scenario import Scenario, lattice, scatter
from tether.wire.messages import Reading

P = Params(bound="safe")
RHO_SLACK = 1e-12
PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def reading2(ranges, degrees, goal=None) -> Reading:
    return Reading(
        0,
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


def disk(params: Params, r: float, dim: int = 2) -> float:
    """Radius of the midpoint disk for a neighbour at measured range r, straight from eq. S1."""
    chi = 2 * math.sin(params.angle_error / 2)
    if dim == 3:
        chi *= math.sqrt(1 + math.cos(params.angle_error / 2) ** 2)
    return (params.d_max - params.range_error - (r + params.range_error) * chi) / 2 - params.margin


def ball(params: Params, r: float) -> float:
    return max(0.0, (params.d_m - r) / 2 - params.margin)


def unit_vector(phi: float, theta: float) -> np.ndarray:
    return np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)])


# ---------------------------------------------------------------- the error of x̂ (eq. S1, S2)


def test_mode_is_registered():
    assert "safe" in BOUND_MODES
    assert Params(bound="safe").bound == "safe"


def test_chord_bound_2d():
    for deg in (0.0, 1.0, 12.0, 45.0, 89.0):
        assert chord_bound(2, math.radians(deg)) == pytest.approx(2 * math.sin(math.radians(deg) / 2), abs=1e-15)


@pytest.mark.parametrize("deg", [1.0, 12.0, 45.0, 89.0])
def test_chord_bound_3d_is_the_exact_worst_case(deg):
    d = math.radians(deg)
    chi = chord_bound(3, d)
    assert chi <= 2 * math.sin(d) + 1e-15  # the bound is valid (Δθ < 109.47°) but looser
    theta = np.linspace(0.0, math.pi, 1801)[:, None, None]
    a = np.linspace(-d, d, 21)[None, :, None]
    b = np.linspace(-d, d, 21)[None, None, :]
    true = np.stack(np.broadcast_arrays(np.sin(theta) * 1.0, 0 * theta, np.cos(theta)), -1)
    seen = np.stack(
        np.broadcast_arrays(np.sin(theta + b) * np.cos(a), np.sin(theta + b) * np.sin(a), np.cos(theta + b)), -1
    )
    chords = np.linalg.norm(seen - true, axis=-1)
    assert chords.max() <= chi + 1e-12
    worst = np.linalg.norm(unit_vector(d, math.pi / 2 - d / 2 + d) - unit_vector(0.0, math.pi / 2 - d / 2))
    assert worst == pytest.approx(chi, abs=1e-12)  # attained near the equator, θ = π/2 − Δθ/2
    # the identity behind eq. S2: |û − u|² = 4 sin²(b/2) + 4 sin θ sin(θ + b) sin²(a/2), so near the
    # pole (θ' = θ + Δθ > θ) the azimuth error moves the direction by more than 2 sin θ sin(Δθ/2)
    identity = 4 * np.sin(b / 2) ** 2 + 4 * np.sin(theta) * np.sin(theta + b) * np.sin(a / 2) ** 2
    np.testing.assert_allclose(chords**2, np.broadcast_to(identity, chords.shape), atol=1e-12)


ERROR_CASES = st.sampled_from([-1.0, 1.0, 0.0, 0.5, -0.37])


@settings(max_examples=300, deadline=None)
@given(
    dim=st.sampled_from([2, 3]),
    r=st.one_of(st.floats(0.0, 13.0), st.sampled_from([0.0, 0.05, 0.13, 12.87, 13.0])),
    phi=st.floats(-math.pi, math.pi),
    theta=st.one_of(st.floats(0.0, math.pi), st.sampled_from([0.0, 1e-9, math.pi])),
    er=ERROR_CASES,
    ea=ERROR_CASES,
    eb=ERROR_CASES,
    deg=st.sampled_from([0.0, 12.0, 45.0, 89.0]),
)
def test_position_error_bounds_the_measured_position(dim, r, phi, theta, er, ea, eb, deg):
    """|x̂ − x| ≤ e(r̂) with r̂ = max(0, r + e_r) clamped as world/sensing does, every error ≤ its bound."""
    params = Params(angle_error_deg=deg)
    r_hat = max(0.0, r + er * params.range_error)
    if dim == 2:
        x = r * np.array([math.cos(phi), math.sin(phi)])
        bearings = np.array([[phi + ea * params.angle_error]])
    else:
        x = r * unit_vector(phi, theta)
        bearings = np.array([[phi + ea * params.angle_error, theta + eb * params.angle_error]])
    x_hat = r_hat * directions(bearings, dim)[0]
    assert np.linalg.norm(x_hat - x) <= position_error(np.array([r_hat]), params, dim)[0] + 1e-12


def test_safe_radii_arithmetic():
    b, d = safe_radii(np.array([0.0, 12.0, P.d_m, P.d_max + P.range_error]), P, 2)
    np.testing.assert_allclose(b, [P.d_m / 2 - P.margin, (P.d_m - 12.0) / 2 - P.margin, 0.0, 0.0])
    np.testing.assert_allclose(d, [disk(P, r) for r in (0.0, 12.0, P.d_m, P.d_max + P.range_error)])
    assert safe_radii(np.array([5.0]), P, 3)[1][0] < safe_radii(np.array([5.0]), P, 2)[1][0]


# ---------------------------------------------------------------- α on hand-made readings


def leader(speed: float, **kw) -> Params:
    return Params(bound="safe", leader_speed=speed, **kw)


AT_DM = reading2([P.d_m], [0.0])


def toward(speed, reading=AT_DM, goal=(1.0, 0.0), **kw):
    r = Reading(reading.tick, reading.dim, reading.ranges, reading.bearings, np.asarray(goal, float))
    return steer(leader(speed, **kw), r)


def test_neighbour_exactly_at_d_m_toward_it():
    rho = disk(P, P.d_m)
    lo, hi = P.d_m / 2 - rho, P.d_m / 2 + rho
    assert 1.3 < lo < 1.4 and 11.4 < hi < 11.6
    full = toward(3.0)
    np.testing.assert_array_equal(full.step, [3.0, 0.0])  # disk only: eq. 3 would allow nothing
    assert full.bound == 3.0
    short = toward(1.0)  # too short to reach the disk, and the ball is the origin
    assert short.step.tolist() == [0.0, 0.0] and short.bound == 0.0
    assert toward(lo + 1e-6).bound == pytest.approx(lo + 1e-6)
    far = toward(20.0)
    assert far.bound == pytest.approx(hi, abs=1e-12)
    np.testing.assert_allclose(far.step, [hi, 0.0], atol=1e-12)


def test_neighbour_exactly_at_d_m_away_and_sideways():
    for goal in ((-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)):
        for speed in (0.3, 3.0, 30.0):
            decision = toward(speed, goal=goal)
            assert decision.step.tolist() == [0.0, 0.0] and decision.bound == 0.0
    # 30° off the neighbour the ray crosses the disk: a long enough step enters it; 60° off it misses
    slant = toward(30.0, goal=(math.sqrt(3) / 2, 0.5))
    along, across = P.d_m / 2 * math.sqrt(3) / 2, P.d_m / 2 * 0.5
    assert slant.bound == pytest.approx(along + math.sqrt(disk(P, P.d_m) ** 2 - across**2), abs=1e-12)
    assert toward(30.0, goal=(0.5, math.sqrt(3) / 2)).bound == 0.0


def test_the_largest_alpha_may_skip_a_gap():
    """Neighbour at 12: ball [0, 0.435], disk chord [0.83, …]: 0.6 falls in the gap → the ball's end."""
    reading = reading2([12.0], [0.0])
    b, lo = ball(P, 12.0), 6.0 - disk(P, 12.0)
    assert b < 0.6 < lo < 1.0
    assert toward(0.6, reading).bound == b
    np.testing.assert_allclose(toward(0.6, reading).step, [b, 0.0], atol=1e-15)
    np.testing.assert_array_equal(toward(1.0, reading).step, [1.0, 0.0])
    strict = steer(
        Params(bound="strict", leader_speed=1.0), Reading(0, 2, reading.ranges, reading.bearings, np.array([1.0, 0.0]))
    )
    assert np.linalg.norm(strict.step) == pytest.approx(b)


def test_every_neighbour_must_admit_the_step():
    behind = reading2([P.d_m, 3.0], [0.0, 180.0])
    np.testing.assert_array_equal(toward(3.0, behind).step, [3.0, 0.0])  # 3 ≤ ball of the one at 3
    assert toward(6.0, behind).bound == pytest.approx(ball(P, 3.0))  # only the ball admits it behind
    square = reading2([P.d_m, P.d_m], [0.0, 90.0])
    assert toward(3.0, square).bound == 0.0  # the ray misses the second neighbour's disk


def test_follower_toward_a_neighbour_at_d_m():
    slow = steer(P, AT_DM)  # eq. 14: 2γ(d_m − d0) = 0.61 < lo
    assert slow.desired[0] == pytest.approx(2 * P.gain * (P.d_m - P.d0))
    assert slow.step.tolist() == [0.0, 0.0]
    fast = steer(Params(bound="safe", gain=0.5), AT_DM)
    np.testing.assert_array_equal(fast.step, fast.desired)
    assert not slow.leader and slow.corner


def test_3d_neighbour_at_d_m_on_the_axis():
    up = reading3([P.d_m], [[0.0, 0.0]])
    rho = disk(P, P.d_m, dim=3)
    assert rho == pytest.approx(safe_radii(np.array([P.d_m]), P, 3)[1][0])
    lo, hi = P.d_m / 2 - rho, P.d_m / 2 + rho
    goal = np.array([0.0, 0.0, 1.0])
    go = lambda speed: steer(leader(speed), Reading(0, 3, up.ranges, up.bearings, goal))  # noqa: E731
    np.testing.assert_array_equal(go(3.0).step, [0.0, 0.0, 3.0])
    assert go(lo - 1e-3).bound == 0.0
    assert go(20.0).bound == pytest.approx(hi, abs=1e-12)
    sideways = steer(leader(20.0), Reading(0, 3, up.ranges, up.bearings, np.array([1.0, 0.0, 0.0])))
    assert sideways.bound == 0.0


def test_lone_robots_and_v_max():
    assert steer(P, reading2([], [])).step.tolist() == [0.0, 0.0]
    lone = steer(leader(100.0), reading2([], [], goal=[0.0, 1.0]))
    assert lone.step.tolist() == pytest.approx([0.0, P.d_m / 2]) and lone.bound == P.d_m / 2
    assert admissible(P, reading2([], [], goal=[0.0, 1.0]), np.array([0.0, P.d_m / 2]))
    assert not admissible(P, reading2([], []), np.array([0.0, 1e-6]))
    # v_max caps the ray first: 2 ≥ lo still reaches the disk, 1 does not
    assert toward(3.0, v_max=2.0).bound == pytest.approx(2.0)
    assert toward(3.0, v_max=1.0).bound == 0.0


def test_bound_for_and_admissible():
    reading = reading2([12.0, 7.0], [0.0, 100.0], goal=[1.0, 0.0])
    params = leader(1.0)
    decision = steer(params, reading)
    assert bound_for(params, reading) == decision.bound
    assert admissible(params, reading, decision.step, tolerance=1e-12)
    gap = AT_DM
    assert admissible(P, gap, np.array([3.0, 0.0]))  # disk only
    assert not admissible(P, gap, np.array([1.0, 0.0]))  # neither
    assert admissible(P, gap, np.zeros(2))  # standing still is always admissible
    assert not admissible(Params(bound="strict"), gap, np.array([3.0, 0.0]))
    with pytest.raises(ValueError):
        admissible(P, gap, np.zeros(3))


ANGLE = st.floats(-math.pi, math.pi)
RANGE = st.one_of(st.floats(0.0, 13.13), st.sampled_from([0.0, 8.5, P.d_m, P.d_max, P.d_max + P.range_error]))


@st.composite
def safe_readings(draw, dim):
    count = draw(st.integers(0, 6))
    ranges = np.array(draw(st.lists(RANGE, min_size=count, max_size=count)))
    angles = [draw(ANGLE) if k == 0 else draw(st.floats(0.0, math.pi)) for _ in range(count) for k in range(dim - 1)]
    goal = None
    if draw(st.booleans()):
        raw = np.array(draw(st.lists(st.floats(-1, 1), min_size=dim, max_size=dim)))
        goal = raw / np.linalg.norm(raw) if np.linalg.norm(raw) > 1e-3 else np.eye(dim)[0]
    return Reading(0, dim, ranges, np.array(angles, float).reshape(count, dim - 1), goal)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    dim=st.sampled_from([2, 3]),
    data=st.data(),
    speed=st.sampled_from([0.3, 3.0, 30.0]),
    gain=st.sampled_from([0.07, 0.5]),
    v_max=st.one_of(st.none(), st.floats(0.1, 5.0)),
)
def test_alpha_is_the_largest_admissible_fraction(dim, data, speed, gain, v_max):
    params = Params(bound="safe", leader_speed=speed, gain=gain, v_max=v_max)
    reading = data.draw(safe_readings(dim))
    decision = steer(params, reading)
    assert admissible(params, reading, decision.step, tolerance=1e-12)
    v = decision.desired if v_max is None else limit(decision.desired, v_max)
    length = float(np.linalg.norm(v))
    if length == 0.0 or len(reading.ranges) == 0:
        return
    alpha = decision.bound / length
    for beta in np.linspace(0.0, 1.0, 201):
        if beta > alpha + 1e-9:  # strictly inside by 1e-9: no admissible fraction beyond α
            assert not admissible(params, reading, beta * v, tolerance=-1e-9), (beta, alpha)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("cost", ["gradient", "exact", "farthest"])
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_steering_contract_in_safe_mode(dim, cost, data):
    params = Params(
        bound="safe",
        cost=cost,
        gain=data.draw(st.sampled_from([0.07, 3.0])),
        v_max=data.draw(st.one_of(st.none(), st.floats(0.01, 2.0))),
        angle_error_deg=data.draw(st.sampled_from([0.0, 12.0, 45.0])),
    )
    check_steering_contract(params, data.draw(safe_readings(dim)))


@settings(max_examples=60, deadline=None)
@given(mode=st.sampled_from(["strict", "corner", "corner-all"]), data=st.data(), dim=st.sampled_from([2, 3]))
def test_other_modes_are_unchanged(mode, data, dim):
    params = Params(bound=mode, v_max=data.draw(st.one_of(st.none(), st.floats(0.05, 1.0))), leader_speed=3.0)
    reading = data.draw(safe_readings(dim))
    decision = steer(params, reading)
    expected = limit(decision.desired, bound_for(params, reading))
    if params.v_max is not None:
        expected = limit(expected, params.v_max)
    assert decision.step.tobytes() == expected.tobytes()


# ---------------------------------------------------------------- one pair, every error sign (four combinations)


def _reading_of(x: np.ndarray, er: float, angles: tuple, params: Params, goal) -> Reading:
    r = float(np.linalg.norm(x))
    if len(x) == 2:
        bearings = [[math.atan2(x[1], x[0]) + angles[0] * params.angle_error]]
    else:
        zenith = math.acos(max(-1.0, min(1.0, x[2] / r)))
        bearings = [[math.atan2(x[1], x[0]) + angles[0] * params.angle_error, zenith + angles[1] * params.angle_error]]
    return Reading(0, len(x), np.array([max(0.0, r + er * params.range_error)]), np.array(bearings), goal)


@settings(max_examples=40, deadline=None)
@given(
    dim=st.sampled_from([2, 3]),
    distance=st.sampled_from([P.d_m, P.d_max, 12.0, 10.5, 5.0, 0.1]),
    phi=ANGLE,
    theta=st.floats(0.05, math.pi - 0.05),
    speed=st.sampled_from([0.6, 1.5, 4.0, 30.0]),
    aims=st.lists(st.floats(-math.pi, math.pi), min_size=2, max_size=2),
)
def test_a_pair_stays_linked_for_every_error_sign(dim, distance, phi, theta, speed, aims):
    """Both robots lead (arbitrary goals, long steps to the edge of the disks), each reads the other
    with errors at ±Δr, ±Δθ in every combination: the new distance never exceeds d_max."""
    params = Params(bound="safe", leader_speed=speed)
    x = distance * (np.array([math.cos(phi), math.sin(phi)]) if dim == 2 else unit_vector(phi, theta))
    while np.linalg.norm(x) > distance:  # the pair starts linked: no rounding past d_max
        x = x * (1 - 2.0**-52)
    goals = []
    for aim in aims:  # aim 0 points at the partner, others turn away from it
        along = x / distance
        side = np.zeros(dim)
        side[int(np.argmin(np.abs(along)))] = 1.0
        side = side - (side @ along) * along
        goals.append(math.cos(aim) * along + math.sin(aim) * side / np.linalg.norm(side))
    signs = list(itertools.product([-1.0, 1.0], repeat=dim))  # range sign, then each angle's sign
    steps_a = [steer(params, _reading_of(x, s[0], s[1:] + (0.0,), params, goals[0])).step for s in signs]
    steps_b = [steer(params, _reading_of(-x, s[0], s[1:] + (0.0,), params, -goals[1])).step for s in signs]
    for va in steps_a:
        for vb in steps_b:
            assert np.linalg.norm(x + vb - va) <= params.d_max


@pytest.mark.parametrize("dim", [2, 3])
def test_the_worst_pair_is_tight(dim):
    """Worst errors (range −Δr from d_max, both angles +Δθ at θ = π/2 − Δθ/2): each robot steps to the
    point of its disk farthest from the true midpoint, the partner mirrored (its frame turned by π).
    The pair ends within d_max, with slack only e − |x̂ − x|; in 3D the planar chord would fail."""
    d, r = P.angle_error, P.d_max
    r_hat = r - P.range_error
    if dim == 2:
        x, bearings = r * np.array([1.0, 0.0]), np.array([[d]])
    else:
        x, bearings = r * unit_vector(0.0, math.pi / 2 - d / 2), np.array([[d, math.pi / 2 + d / 2]])
    x_hat = r_hat * directions(bearings, dim)[0]
    error = float(np.linalg.norm(x_hat - x))
    e = position_error(np.array([r_hat]), P, dim)[0]
    assert error <= e
    if dim == 3:
        assert error > P.range_error + (r_hat + P.range_error) * 2 * math.sin(d / 2)
    rho = safe_radii(np.array([r_hat]), P, dim)[1][0]
    centre = x_hat / 2
    far = centre + rho * (centre - x / 2) / np.linalg.norm(centre - x / 2)
    length = float(np.linalg.norm(far))
    reading = Reading(0, dim, np.array([r_hat]), bearings, far / length)
    step = steer(leader(length), reading).step  # the steering takes it: α = 1
    np.testing.assert_allclose(step, far, atol=1e-12)
    assert admissible(P, reading, step, tolerance=1e-12)
    if dim == 2:
        turn = -np.eye(2)
    else:
        k = np.cross(x, x_hat)
        k /= np.linalg.norm(k)
        turn = 2 * np.outer(k, k) - np.eye(3)  # rotation by π about k: x → −x, x̂ → −x̂
    np.testing.assert_allclose(turn.T @ -x, x, atol=1e-12)  # the partner reads the same numbers
    distance = float(np.linalg.norm(x + turn @ step - step))
    assert distance <= P.d_max
    assert distance >= P.d_max - (e - error) - 1e-8


# ---------------------------------------------------------------- Theorem 1 for 'safe' (and 'strict')


@st.composite
def groups(draw, dim, bound):
    robots = draw(st.integers(3, 14))
    most = robots * (robots - 1) // 2
    links = draw(st.integers(robots - 1, max(robots - 1, most // 2)))
    seed = draw(st.integers(0, 10_000))
    params = Params(
        bound=bound,
        cost=draw(st.sampled_from(["gradient", "exact", "farthest"])),
        gain=draw(st.sampled_from([0.07, 0.5])),
        leader_speed=draw(st.sampled_from([0.3, 3.0, 10.0])),
    )
    positions = scatter(robots, links, dim, params.d_max, seed)
    leader = draw(st.one_of(st.none(), st.integers(0, robots - 1)))
    heading = draw(st.lists(st.floats(-1, 1), min_size=dim, max_size=dim).filter(lambda v: np.linalg.norm(v) > 0.1))
    return Scenario("prop", dim, params, positions, leader=leader, heading=heading, seed=seed)


EDGE = st.sampled_from([P.d_m, P.d_max, P.d_max * (1 - 1e-12), P.d_m + P.range_error / 2, 12.0, 9.0])


@st.composite
def trees_at_the_edge(draw, dim, bound):
    """Hypothesis-drawn trees whose edges are exactly d_m or d_max long (or just inside): every
    robot starts with at least one neighbour at the limit."""
    robots = draw(st.integers(3, 10))
    points = [np.zeros(dim)]
    for k in range(1, robots):
        parent = points[draw(st.integers(0, k - 1))]
        raw = np.array(
            draw(st.lists(st.floats(-1, 1), min_size=dim, max_size=dim).filter(lambda v: np.linalg.norm(v) > 0.2))
        )
        length = draw(EDGE)
        offset = length * raw / np.linalg.norm(raw)
        while not len(geometry.links(np.array([parent, parent + offset]), length)):
            offset = offset * (1 - 2.0**-52)  # rounding must not push it past the limit, as geometry.links sees it
        points.append(parent + offset)
    positions = np.array(points)
    assume(
        len(np.unique(positions, axis=0)) == robots
        and np.linalg.norm(positions[:, None] - positions[None], axis=2)[np.triu_indices(robots, 1)].min() > 1e-6
    )
    params = Params(
        bound=bound, gain=draw(st.sampled_from([0.07, 0.5, 2.0])), leader_speed=draw(st.sampled_from([3.0, 30.0]))
    )
    heading = np.eye(dim)[draw(st.integers(0, dim - 1))]
    return Scenario(
        "edge",
        dim,
        params,
        positions,
        leader=draw(st.integers(0, robots - 1)),
        heading=heading,
        seed=draw(st.integers(0, 1000)),
        body_frames=draw(st.sampled_from(["random", "aligned"])),
    )


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_safe_keeps_every_link(dim, data):
    check_links_kept(data.draw(groups(dim, "safe")), ticks=15, noise="extreme")


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_safe_keeps_every_link_from_neighbours_at_the_limit(dim, data):
    check_links_kept(data.draw(trees_at_the_edge(dim, "safe")), ticks=15, noise="extreme")


@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_strict_keeps_every_link_too(dim, data):
    check_links_kept(
        data.draw(st.one_of(groups(dim, "strict"), trees_at_the_edge(dim, "strict"))), ticks=15, noise="extreme"
    )


@pytest.mark.parametrize("dim", [2, 3])
def test_safe_keeps_every_link_on_lattices_at_exactly_d_m_and_d_max(dim):
    for spacing, speed in ((P.d_m, 30.0), (P.d_max, 3.0)):
        params = Params(bound="safe", gain=0.5, leader_speed=speed)
        layers = 2 if dim == 3 else None
        s = Scenario("lattice", dim, params, lattice(3, 4, spacing, layers), leader=5, heading=np.eye(dim)[1], seed=3)
        check_links_kept(s, ticks=25, noise="extreme")
