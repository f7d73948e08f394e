"""Bound mode 'safe' (docs/safe-bound.md): the α arithmetic of the ball-or-disk rule on hand-made
readings (neighbours exactly at d_m, the gap between ball and disk, every neighbour must admit),
the audit predicate, α as the largest admissible fraction, and the proof's tight cases: one pair,
every error sign, and the worst pair ending exactly at d_max less the slack of eq. S1.
(Theorem 1 runs for 'safe' are in test_law_conformance.py.)"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from law_strategies import batches, reading2, reading3

from tether import law
from tether.law.bounds import position_error
from tether.law.rows import unit_directions
from tether.law.safe import safe_radii
from tether.law.steps import limit
from tether.params import BOUND_MODES, Params
from tether.readings import Readings

P = Params(bound="safe")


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


def leader(speed: float, **kw) -> Params:
    return Params(bound="safe", leader_speed=speed, **kw)


def with_goal(reading: Readings, goal) -> Readings:
    return Readings.one(reading.ranges, reading.bearings, np.asarray(goal, float), dim=reading.dim)


def decide(params: Params, reading: Readings):
    """(step, allowed length) of a batch of one."""
    d = law.steer(params, reading)
    return d.steps[0], float(d.bounds[0])


def admits(params: Params, reading: Readings, step, tolerance: float = 1e-9) -> bool:
    return bool(law.admissible(params, reading, np.asarray(step, float)[None], tolerance)[0])


AT_DM = reading2([P.d_m], [0.0])


def toward(speed, reading=AT_DM, goal=(1.0, 0.0), **kw):
    return decide(leader(speed, **kw), with_goal(reading, goal))


def test_mode_is_registered():
    assert "safe" in BOUND_MODES
    assert Params(bound="safe").bound == "safe"


# ---------------------------------------------------------------- α on hand-made readings


def test_neighbour_exactly_at_d_m_toward_it():
    rho = disk(P, P.d_m)
    lo, hi = P.d_m / 2 - rho, P.d_m / 2 + rho
    assert 1.3 < lo < 1.4 and 11.4 < hi < 11.6
    step, bound = toward(3.0)
    np.testing.assert_array_equal(step, [3.0, 0.0])  # disk only: eq. 3 would allow nothing
    assert bound == 3.0
    step, bound = toward(1.0)  # too short to reach the disk, and the ball is the origin
    assert step.tolist() == [0.0, 0.0] and bound == 0.0
    assert toward(lo + 1e-6)[1] == pytest.approx(lo + 1e-6)
    step, bound = toward(20.0)
    assert bound == pytest.approx(hi, abs=1e-12)
    np.testing.assert_allclose(step, [hi, 0.0], atol=1e-12)


def test_neighbour_exactly_at_d_m_away_and_sideways():
    for goal in ((-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)):
        for speed in (0.3, 3.0, 30.0):
            step, bound = toward(speed, goal=goal)
            assert step.tolist() == [0.0, 0.0] and bound == 0.0
    # 30° off the neighbour the ray crosses the disk: a long enough step enters it; 60° off it misses
    along, across = P.d_m / 2 * math.sqrt(3) / 2, P.d_m / 2 * 0.5
    assert toward(30.0, goal=(math.sqrt(3) / 2, 0.5))[1] == pytest.approx(
        along + math.sqrt(disk(P, P.d_m) ** 2 - across**2), abs=1e-12
    )
    assert toward(30.0, goal=(0.5, math.sqrt(3) / 2))[1] == 0.0


def test_the_largest_alpha_may_skip_a_gap():
    """Neighbour at 12: ball [0, 0.435], disk chord [0.83, …]: 0.6 falls in the gap → the ball's end."""
    reading = reading2([12.0], [0.0])
    b, lo = ball(P, 12.0), 6.0 - disk(P, 12.0)
    assert b < 0.6 < lo < 1.0
    step, bound = toward(0.6, reading)
    assert bound == b
    np.testing.assert_allclose(step, [b, 0.0], atol=1e-15)
    np.testing.assert_array_equal(toward(1.0, reading)[0], [1.0, 0.0])
    strict, _ = decide(Params(bound="strict", leader_speed=1.0), with_goal(reading, [1.0, 0.0]))
    assert np.linalg.norm(strict) == pytest.approx(b)


def test_every_neighbour_must_admit_the_step():
    behind = reading2([P.d_m, 3.0], [0.0, 180.0])
    np.testing.assert_array_equal(toward(3.0, behind)[0], [3.0, 0.0])  # 3 ≤ ball of the one at 3
    assert toward(6.0, behind)[1] == pytest.approx(ball(P, 3.0))  # only the ball admits it behind
    square = reading2([P.d_m, P.d_m], [0.0, 90.0])
    assert toward(3.0, square)[1] == 0.0  # the ray misses the second neighbour's disk


def test_follower_toward_a_neighbour_at_d_m():
    d = law.steer(P, AT_DM, corners=True)  # eq. 14: 2γ(d_m − d0) = 0.61 < lo
    assert d.desired[0, 0] == pytest.approx(2 * P.gain * (P.d_m - P.d0))
    assert d.steps[0].tolist() == [0.0, 0.0]
    assert d.corners[0]  # a corner, and 'safe' needs no exemption for it
    fast = law.steer(Params(bound="safe", gain=0.5), AT_DM)
    np.testing.assert_array_equal(fast.steps, fast.desired)


def test_3d_neighbour_at_d_m_on_the_axis():
    up = reading3([P.d_m], [[0.0, 0.0]])
    rho = disk(P, P.d_m, dim=3)
    assert rho == pytest.approx(safe_radii(np.array([P.d_m]), P, 3)[1][0])
    lo, hi = P.d_m / 2 - rho, P.d_m / 2 + rho

    def go(speed, goal=(0.0, 0.0, 1.0)):
        return decide(leader(speed), with_goal(up, goal))

    np.testing.assert_array_equal(go(3.0)[0], [0.0, 0.0, 3.0])
    assert go(lo - 1e-3)[1] == 0.0
    assert go(20.0)[1] == pytest.approx(hi, abs=1e-12)
    assert go(20.0, (1.0, 0.0, 0.0))[1] == 0.0  # sideways


def test_lone_robots_and_v_max():
    assert decide(P, reading2([], []))[0].tolist() == [0.0, 0.0]
    step, bound = decide(leader(100.0), reading2([], [], goal=[0.0, 1.0]))
    assert step.tolist() == pytest.approx([0.0, P.d_m / 2]) and bound == P.d_m / 2
    assert admits(P, reading2([], [], goal=[0.0, 1.0]), [0.0, P.d_m / 2])
    assert not admits(P, reading2([], []), [0.0, 1e-6])
    # v_max caps the ray first: 2 ≥ lo still reaches the disk, 1 does not
    assert toward(3.0, v_max=2.0)[1] == pytest.approx(2.0)
    assert toward(3.0, v_max=1.0)[1] == 0.0


def test_bounds_and_admissible():
    reading = reading2([12.0, 7.0], [0.0, 100.0], goal=[1.0, 0.0])
    step, _ = decide(leader(1.0), reading)
    assert admits(leader(1.0), reading, step, tolerance=1e-12)
    assert admits(P, AT_DM, [3.0, 0.0])  # disk only
    assert not admits(P, AT_DM, [1.0, 0.0])  # neither
    assert admits(P, AT_DM, [0.0, 0.0])  # standing still is always admissible
    assert not admits(Params(bound="strict"), AT_DM, [3.0, 0.0])
    with pytest.raises(ValueError):
        law.admissible(P, AT_DM, np.zeros((1, 3)))


def test_safe_admits_every_strict_step():
    """A strict step satisfies the ball of every neighbour (docs/safe-bound.md, Margin)."""
    rng = np.random.default_rng(11)
    for _ in range(50):
        m = int(rng.integers(1, 6))
        reading = reading2(rng.uniform(0, 13.13, m), rng.uniform(-180, 180, m), goal=[1.0, 0.0])
        step, _ = decide(Params(bound="strict", leader_speed=30.0), reading)
        assert admits(P, reading, step, tolerance=0.0)


# ---------------------------------------------------------------- α is the largest admissible fraction


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    dim=st.sampled_from([2, 3]),
    data=st.data(),
    speed=st.sampled_from([0.3, 3.0, 30.0]),
    gain=st.sampled_from([0.07, 0.5]),
    v_max=st.one_of(st.none(), st.floats(0.1, 5.0)),
)
def test_alpha_is_the_largest_admissible_fraction(dim, data, speed, gain, v_max):
    params = Params(bound="safe", leader_speed=speed, gain=gain, v_max=v_max)
    readings = data.draw(batches(dim, most=6, size=3, min_size=1))
    d = law.steer(params, readings)
    assert law.admissible(params, readings, d.steps, tolerance=1e-12).all()
    capped = d.desired if v_max is None else limit(d.desired, v_max)
    for b in range(len(readings)):
        v = capped[b]
        length = float(np.linalg.norm(v))
        if length == 0.0 or readings.counts[b] == 0:
            continue
        alpha = d.bounds[b] / length
        betas = np.linspace(0.0, 1.0, 201)
        beyond = betas[betas > alpha + 1e-9]  # strictly inside by 1e-9: no admissible fraction beyond α
        if len(beyond):
            one = readings.reading(b)
            repeated = Readings.concat([one] * len(beyond), dim)
            verdicts = law.admissible(params, repeated, beyond[:, None] * v[None], tolerance=-1e-9)
            assert not verdicts.any(), (beyond[verdicts], alpha)


# ---------------------------------------------------------------- one pair, every error sign (four combinations)


def _reading_of(x: np.ndarray, er: float, angles: tuple, params: Params, goal) -> Readings:
    r = float(np.linalg.norm(x))
    if len(x) == 2:
        bearings = [[math.atan2(x[1], x[0]) + angles[0] * params.angle_error]]
    else:
        zenith = math.acos(max(-1.0, min(1.0, x[2] / r)))
        bearings = [[math.atan2(x[1], x[0]) + angles[0] * params.angle_error, zenith + angles[1] * params.angle_error]]
    return Readings.one([max(0.0, r + er * params.range_error)], bearings, goal, dim=len(x))


@settings(max_examples=40, deadline=None)
@given(
    dim=st.sampled_from([2, 3]),
    distance=st.sampled_from([P.d_m, P.d_max, 12.0, 10.5, 5.0, 0.1]),
    phi=st.floats(-math.pi, math.pi),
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
    a = Readings.concat([_reading_of(x, s[0], s[1:] + (0.0,), params, goals[0]) for s in signs], dim)
    b = Readings.concat([_reading_of(-x, s[0], s[1:] + (0.0,), params, -goals[1]) for s in signs], dim)
    for va in law.steer(params, a).steps:
        for vb in law.steer(params, b).steps:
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
    x_hat = r_hat * unit_directions(bearings)[0]
    error = float(np.linalg.norm(x_hat - x))
    e = position_error(np.array([r_hat]), P, dim)[0]
    assert error <= e
    if dim == 3:
        assert error > P.range_error + (r_hat + P.range_error) * 2 * math.sin(d / 2)
    rho = safe_radii(np.array([r_hat]), P, dim)[1][0]
    centre = x_hat / 2
    far = centre + rho * (centre - x / 2) / np.linalg.norm(centre - x / 2)
    length = float(np.linalg.norm(far))
    reading = Readings.one([r_hat], bearings, far / length, dim=dim)
    step, _ = decide(leader(length), reading)  # the steering takes it: α = 1
    np.testing.assert_allclose(step, far, atol=1e-12)
    assert admits(P, reading, step, tolerance=1e-12)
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
