"""Closed forms of the law's compiled kernels (tether.law.rows, steps, bounds, safe): unit directions,
eq. 14, eq. 3, limit, the leader's step, the
canonical order, and the error bound of a measured position (eq. S1,
S2 of docs/safe-bound.md) with the radii of mode 'safe'."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from law_strategies import reading2, reading3

from tether import law
from tether.law import bounds, rows
from tether.law.bounds import chord, position_error
from tether.law.rows import norms, unit_directions
from tether.law.safe import safe_radii
from tether.law.steps import gradient, leader_steps, limit
from tether.params import Params
from tether.readings import Readings

P = Params()
D0 = P.d0


def unit_vector(phi: float, theta: float) -> np.ndarray:
    return np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)])


def positions(readings: Readings) -> np.ndarray:
    return readings.ranges[:, None] * unit_directions(readings.bearings)


# ---------------------------------------------------------------- directions and rows


def test_unit_directions_and_positions_2d_and_3d():
    np.testing.assert_allclose(positions(reading2([2.0, 3.0], [0.0, 90.0])), [[2, 0], [0, 3]], atol=1e-15)
    # 3D columns are [azimuth φ, zenith θ]: direction (sinθ cosφ, sinθ sinφ, cosθ)
    x = positions(reading3([2.0, 5.0, 1.0], [[0.0, math.pi / 2], [math.pi / 2, math.pi / 2], [1.0, 0.0]]))
    np.testing.assert_allclose(x, [[2, 0, 0], [0, 5, 0], [0, 0, 1]], atol=1e-15)
    assert positions(reading2([], [])).shape == (0, 2)
    assert unit_directions(np.zeros((0, 2))).shape == (0, 3)


def test_norms():
    v = np.array([[3.0, 4.0], [0.0, 0.0], [-1.0, 1.0]])
    np.testing.assert_array_equal(norms(v), [5.0, 0.0, math.sqrt(2.0)])
    w = np.array([[1.0, 2.0, 2.0]])
    assert norms(w).tolist() == [3.0]


def test_canonical_orders_each_reading_by_range_then_bearing():
    readings = Readings.concat([reading2([9.0, 3.0, 9.0], [50.0, 10.0, -20.0]), reading2([4.0, 1.0], [0.0, 0.0])], 2)
    ordered, _, _ = rows.ordered(readings)
    assert ordered.ranges.tolist() == [3.0, 9.0, 9.0, 1.0, 4.0]
    np.testing.assert_allclose(np.degrees(ordered.bearings[:, 0]), [10.0, -20.0, 50.0, 0.0, 0.0])
    assert ordered.offsets.tolist() == readings.offsets.tolist()


# ---------------------------------------------------------------- eq. 14


def test_gradient_is_eq_14():
    readings = reading2([10.0, 4.0], [0.0, -90.0])
    v = gradient(readings, unit_directions(readings.bearings), P)
    np.testing.assert_allclose(v[0], 2 * P.gain * np.array([10 - D0, -(4 - D0)]), atol=1e-15)
    np.testing.assert_allclose(law.steer(P, readings).desired[0], v[0], atol=1e-15)


def test_gradient_at_zero_range_uses_the_bearing():
    decision = law.steer(P, reading2([0.0], [90.0]))  # x̂ = 0, but û is the measured bearing
    np.testing.assert_allclose(decision.desired[0], [0.0, -2 * P.gain * D0], atol=1e-15)


def test_gradient_3d_and_of_an_empty_reading():
    readings = Readings.concat([reading3([12.0], [[0.0, 0.0]]), reading3([], np.zeros((0, 2)))], 3)
    v = gradient(readings, unit_directions(readings.bearings), P)
    np.testing.assert_allclose(v, [[0.0, 0.0, 2 * P.gain * (12.0 - D0)], [0.0, 0.0, 0.0]], atol=1e-15)


# ---------------------------------------------------------------- eq. 3 and limit


def test_eq3_arithmetic():
    def eq3(ranges, params=P):
        return float(bounds.eq3(reading2(ranges, [0.0] * len(ranges)), params)[0])

    assert eq3([3.0, 7.0, 5.0]) == pytest.approx((P.d_m - 7.0) / 2 - P.margin)
    assert eq3([P.d_m]) == 0.0
    assert eq3([P.d_max + P.range_error]) == 0.0
    assert eq3([]) == P.d_m / 2
    no_margin = Params(margin=0.0)
    assert eq3([4.0], no_margin) == (no_margin.d_m - 4.0) / 2
    mixed = Readings.concat([reading2([3.0], [0.0]), reading2([], []), reading2([12.0, 1.0], [0.0, 1.0])], 2)
    np.testing.assert_allclose(
        bounds.eq3(mixed, P), [(P.d_m - 3) / 2 - P.margin, P.d_m / 2, (P.d_m - 12) / 2 - P.margin]
    )


def test_limit_scales_to_length():
    np.testing.assert_allclose(limit(np.array([[3.0, 4.0]]), 1.0), [[0.6, 0.8]])
    assert norms(limit(np.array([[0.1, 0.7]]), 0.3))[0] <= 0.3
    np.testing.assert_array_equal(limit(np.array([[3.0, 4.0]]), 0.0), [[0.0, 0.0]])
    np.testing.assert_array_equal(limit(np.array([[3.0, 4.0]]), math.inf), [[3.0, 4.0]])
    np.testing.assert_array_equal(limit(np.array([[0.3, 0.4]]), 1.0), [[0.3, 0.4]])
    np.testing.assert_allclose(limit(np.array([[3.0, 4.0], [3.0, 4.0]]), [1.0, 10.0]), [[0.6, 0.8], [3.0, 4.0]])
    assert limit(np.zeros((0, 3)), 1.0).shape == (0, 3)


def test_limit_never_longer_than_the_length_and_row_by_row_the_same():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(400, 3)) * rng.choice([1e-3, 1.0, 1e3], size=(400, 1))
    lengths = rng.choice([0.0, 0.01, 0.5, 1.0, 2.0, math.inf], size=400)
    rows = limit(v, lengths)
    assert (norms(rows) <= lengths).all()  # the norm the law uses, √((x² + y²) + z²)
    for row, vector, length in zip(rows, v, lengths):
        assert row.tobytes() == limit(vector[None], length)[0].tobytes()
        if norms(vector[None])[0] > length > 0:
            np.testing.assert_allclose(row, vector * length / np.linalg.norm(vector), rtol=1e-14)


# ---------------------------------------------------------------- the leader (§III rule 2)


def test_leader_steps():
    np.testing.assert_allclose(leader_steps(np.array([[3.0, 4.0]]), P), [[0.18, 0.24]])
    assert leader_steps(np.zeros((1, 3)), P).tolist() == [[0.0, 0.0, 0.0]]
    np.testing.assert_allclose(leader_steps(np.array([[0.0, 0.0, 0.5]]), Params(leader_speed=2.0)), [[0, 0, 2.0]])


# ---------------------------------------------------------------- the error of x̂ (eq. S1, S2)


def test_chord_2d():
    for deg in (0.0, 1.0, 12.0, 45.0, 89.0):
        assert chord(2, math.radians(deg)) == pytest.approx(2 * math.sin(math.radians(deg) / 2), abs=1e-15)


@pytest.mark.parametrize("deg", [1.0, 12.0, 45.0, 89.0])
def test_chord_3d_is_the_exact_worst_case(deg):
    d = math.radians(deg)
    chi = chord(3, d)
    assert chi == pytest.approx(2 * math.sin(d / 2) * math.sqrt(1 + math.cos(d / 2) ** 2), abs=1e-15)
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
    # the identity behind eq. S2: |û − u|² = 4 sin²(b/2) + 4 sin θ sin(θ + b) sin²(a/2)
    identity = 4 * np.sin(b / 2) ** 2 + 4 * np.sin(theta) * np.sin(theta + b) * np.sin(a / 2) ** 2
    np.testing.assert_allclose(chords**2, np.broadcast_to(identity, chords.shape), atol=1e-12)


ERROR_CASES = st.sampled_from([-1.0, 1.0, 0.0, 0.5, -0.37])


@settings(max_examples=150, deadline=None)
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
    """|x̂ − x| ≤ e(r̂) with r̂ = max(0, r + e_r) clamped as the sensing does, every error ≤ its bound."""
    params = Params(angle_error_deg=deg)
    r_hat = max(0.0, r + er * params.range_error)
    if dim == 2:
        x = r * np.array([math.cos(phi), math.sin(phi)])
        bearings = np.array([[phi + ea * params.angle_error]])
    else:
        x = r * unit_vector(phi, theta)
        bearings = np.array([[phi + ea * params.angle_error, theta + eb * params.angle_error]])
    x_hat = r_hat * unit_directions(bearings)[0]
    assert np.linalg.norm(x_hat - x) <= position_error(np.array([r_hat]), params, dim)[0] + 1e-12


def test_position_error_closed_form():
    e = position_error(np.array([0.0, 10.0]), P, 2)
    chi = 2 * math.sin(P.angle_error / 2)
    np.testing.assert_allclose(e, [P.range_error + P.range_error * chi, P.range_error + (10.0 + P.range_error) * chi])


def disk(params: Params, r: float, dim: int = 2) -> float:
    """Radius of the midpoint disk for a neighbour at measured range r, straight from eq. S1."""
    chi = 2 * math.sin(params.angle_error / 2)
    if dim == 3:
        chi *= math.sqrt(1 + math.cos(params.angle_error / 2) ** 2)
    return (params.d_max - params.range_error - (r + params.range_error) * chi) / 2 - params.margin


def test_safe_radii_arithmetic():
    ranges = [0.0, 12.0, P.d_m, P.d_max + P.range_error]
    b, d = safe_radii(np.array(ranges), P, 2)
    np.testing.assert_allclose(b, [P.d_m / 2 - P.margin, (P.d_m - 12.0) / 2 - P.margin, 0.0, 0.0])
    np.testing.assert_allclose(d, [disk(P, r) for r in ranges])
    _, d3 = safe_radii(np.array(ranges), P, 3)
    np.testing.assert_allclose(d3, [disk(P, r, 3) for r in ranges])
    assert safe_radii(np.array([5.0]), P, 3)[1][0] < safe_radii(np.array([5.0]), P, 2)[1][0]


def _insertion(offsets, ranges, bearings):
    """The canonical order by insertion (rows.canonical's own fallback, in Python): by range,
    then each bearing, where a comparison with NaN is false."""

    def before(a, b):
        if ranges[a] != ranges[b]:
            return ranges[a] < ranges[b]
        for k in range(bearings.shape[1]):
            if bearings[a, k] != bearings[b, k]:
                return bearings[a, k] < bearings[b, k]
        return False

    order = list(range(len(ranges)))
    for s in range(len(offsets) - 1):
        for i in range(offsets[s] + 1, offsets[s + 1]):
            row, j = order[i], i - 1
            while j >= offsets[s] and before(row, order[j]):
                order[j + 1] = order[j]
                j -= 1
            order[j + 1] = row
    return order


@pytest.mark.parametrize("dim", [2, 3])
def test_canonical_counts_places_as_insertion_orders_them_with_ties_nan_and_long_readings(dim):
    """Places counted where a reading's ranges are distinct, insertion where two tie, one is NaN or
    the reading has more than RANKED_MAX rows: the insertion sort's permutation in every case."""
    generator = np.random.default_rng(dim)
    sizes = [0, 1, 2, 28, rows.RANKED_MAX, rows.RANKED_MAX + 1, 150]
    offsets = np.concatenate([[0], np.cumsum(sizes * 3)]).astype(np.int64)
    ranges = generator.uniform(0.0, 13.0, offsets[-1])
    bearings = generator.uniform(-np.pi, np.pi, (offsets[-1], dim - 1))
    tied = slice(offsets[len(sizes)], offsets[2 * len(sizes)])  # the second copy: whole ranges, many ties
    ranges[tied] = np.round(ranges[tied])
    bearings[tied][::3] = 0.5  # and some of equal bearings too
    for segment in range(2 * len(sizes), 3 * len(sizes)):  # the third copy: a NaN in each reading
        if offsets[segment + 1] > offsets[segment]:
            ranges[generator.integers(offsets[segment], offsets[segment + 1])] = np.nan
    assert rows.canonical(offsets, ranges, bearings).tolist() == _insertion(offsets, ranges, bearings)
