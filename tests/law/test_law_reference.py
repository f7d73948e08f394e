"""tether.law against the plain-loop reference of tests/law/law_reference.py on random readings:
2D and 3D, every mode and cost, leaders and followers, empty readings, neighbours exactly at
d0 / d_m / d_max, corner-heavy batches and 3D batches large enough for the corner screen. Steps,
desired steps and bounds agree to 1e-9 (mode 'rng''s near-tangent lengths to their root's own
conditioning, `root_tolerance`); corner flags agree except where the apex is within 1e-9 of
180° − Δθ (the law's own SLACK of 1e-12 lives there) and within the 3D program's resolution of a
hemisphere (tether.law.corner.RESOLUTION: the law calls such sets no corner, the safe side), and
`law.admissible` agrees with the reference's audit except on steps within 1e-10 of an edge of it.
Where a flag is skipped in modes 'corner' / 'corner-all', the reading's step is skipped too (its
bound hangs on the flag)."""

from __future__ import annotations

import dataclasses
import math

import law_reference as ref
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from law_strategies import batches, params, reading2, reading3, reading_of, single

from tether import law
from tether.law import corner as law_corner
from tether.model import initial, observation, setup, transition
from tether.params import Params
from tether.readings import Readings
from tether.scenario import builtin

STEP_TOLERANCE = 1e-9
APEX_BAND = 1e-9
AUDIT_BAND = 1e-10
HEMISPHERE_GAP = law_corner.RESOLUTION
"""The 3D program's resolution next to π (test_law_corner.py pins it): with angle_error_deg ≈ 0
(threshold π − 1e-12) a 3D reading whose apex lies that close to π is a corner for the reference and
not for the law. Only that one-sided case, in 3D, within this band of π, is skipped."""
EPS = float(np.finfo(float).eps)


def root_tolerance(params: Params, bound: float) -> float:
    """STEP_TOLERANCE, widened where mode 'rng''s allowed length is the root of q_r(s) = R² near
    tangency: its discriminant 4R² − r²·sin²β is then a difference of nearly equal terms, of
    absolute error ~ 4R²·ε, so the length (about √disc there) is good to ~ 4R²·ε / (4·length);
    four times that is allowed (at a length of 1.9e-6, 2e-8; at a length of 1, 4e-14 more)."""
    if params.bound != "rng" or math.isinf(bound):
        return STEP_TOLERANCE
    four_r2 = (params.d_max - 2.0 * params.margin) ** 2
    return STEP_TOLERANCE + four_r2 * EPS / max(bound, math.sqrt(four_r2 * EPS))


PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def near_threshold(params: Params, decision: ref.Decision) -> bool:
    return not math.isnan(decision.apex) and abs(decision.apex - ref.threshold(params)) < APEX_BAND


def known_hemisphere_gap(readings: Readings, decision: ref.Decision, flag: bool) -> bool:
    """The reading falls within the 3D program's resolution of π (HEMISPHERE_GAP)."""
    return readings.dim == 3 and decision.corner and not flag and decision.apex > math.pi - HEMISPHERE_GAP


def assert_matches(params: Params, readings: Readings) -> None:
    """law.steer (with and without corner flags) equals the reference on every reading."""
    flagged = law.steer(params, readings, corners=True)
    plain = law.steer(params, readings)
    assert plain.steps.tobytes() == flagged.steps.tobytes(), "asking for the corner flags changed a step"
    expected = ref.steer(params, readings)
    assert len(expected) == len(readings) == len(flagged.steps)
    for b, want in enumerate(expected):
        where = f"reading {b} {readings.reading(b).ranges.tolist()} {readings.reading(b).bearings.tolist()} {params}"
        ambiguous = near_threshold(params, want) or known_hemisphere_gap(readings, want, bool(flagged.corners[b]))
        if not ambiguous:
            assert bool(flagged.corners[b]) == want.corner, f"corner flag (apex {want.apex!r}), {where}"
        if ambiguous and params.bound in ("corner", "corner-all"):
            continue  # the bound itself hangs on the ambiguous flag
        np.testing.assert_allclose(flagged.desired[b], want.desired, rtol=1e-12, atol=STEP_TOLERANCE, err_msg=where)
        tolerance = root_tolerance(params, want.bound)
        np.testing.assert_allclose(flagged.steps[b], want.step, rtol=0, atol=tolerance, err_msg=where)
        if math.isinf(want.bound):
            assert flagged.bounds[b] == math.inf, where
        else:
            assert abs(flagged.bounds[b] - want.bound) <= tolerance, (flagged.bounds[b], want.bound, where)


# ---------------------------------------------------------------- the reference on its own closed forms


def test_the_reference_on_known_cases():
    """The reference's own arithmetic, before it judges anything."""
    assert ref.apex_2d([(math.radians(170.0),), (math.radians(-170.0),)]) == pytest.approx(math.radians(20.0))
    assert ref.apex_2d([(0.0,)]) == 0.0
    assert ref.apex_2d([(0.0,), (2 * math.pi / 3,), (-2 * math.pi / 3,)]) == pytest.approx(4 * math.pi / 3)
    assert ref.cone_cosine([(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]) == pytest.approx(1 / math.sqrt(3))
    assert ref.cone_cosine([(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)]) <= 0.0
    tetra = [tuple(v / np.linalg.norm(v)) for v in np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)]
    assert ref.cone_cosine(tetra) < 0.0  # the origin is inside their hull
    assert ref.apex_3d([(0.0, 0.0, 1.0)]) == 0.0
    x = ref.Reading(2, (10.0, 4.0), ((0.0,), (-math.pi / 2,)), (0.0, 0.0), False)
    P = Params()
    np.testing.assert_allclose(
        ref.gradient(P, x), [2 * P.gain * (10 - P.d0), 2 * P.gain * (4 - P.d0) * -1.0], atol=1e-15
    )
    assert ref.eq3(P, ()) == P.d_m / 2 and ref.eq3(P, (P.d_m,)) == 0.0
    assert ref.chord(2, math.radians(12.0)) == pytest.approx(2 * math.sin(math.radians(6.0)))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-math.pi, math.pi), min_size=1, max_size=6))
def test_the_reference_3d_cone_agrees_with_its_2d_gap_in_a_plane(angles):
    """(Compared as cosines of the half-apex: acos near 1 loses half the digits of a tiny apex; near
    an apex of π the hull's nearest point, a difference of unit vectors, carries ~1e-12 of rounding:
    [0, 3.14152639] gave 3.3130948e-05 against 3.3130949e-05.)"""
    flat = [(math.cos(a), math.sin(a), 0.0) for a in angles]
    apex2 = ref.apex_2d([(a,) for a in angles])
    if apex2 < math.pi - 1e-9:
        assert ref.cone_cosine(flat) == pytest.approx(math.cos(apex2 / 2), abs=1e-10)
    else:
        assert ref.cone_cosine(flat) <= 1e-9


# ---------------------------------------------------------------- law.steer against the reference


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_steer_matches_the_reference(dim, data):
    p = data.draw(params(costs=("gradient",)))
    assert_matches(p, data.draw(batches(dim, most=8, size=8)))


@pytest.mark.parametrize("cost", ["exact", "farthest"])
@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_steer_matches_the_reference_for_the_exact_costs(dim, cost, data):
    p = data.draw(params(costs=(cost,)))
    assert_matches(p, data.draw(batches(dim, most=5, size=5)))


def test_a_near_tangent_cap_root_agrees_to_its_conditioning():
    """A leader whose one neighbour, at d_max, lies 1.5e-7 rad off square to its goal: the cap's
    root has a discriminant of ~1e-12 (from 169 − 169·sin²β), the law and the reference compute it
    with different rounding and differ by 3.7e-9, which the root's conditioning allows."""
    p = Params(13.0, 8.5, range_error=0.13, angle_error_deg=0.0, gain=0.07, bound="rng", cost="farthest", margin=0.0)
    p = dataclasses.replace(p, leader_speed=0.3, certificate="joint", follower_certificate="none", step_rule="cap")
    readings = Readings(
        dim=3,
        offsets=np.array([0, 1]),
        ranges=np.array([13.0]),
        bearings=np.array([[1.7559501027828356e-07, 1.0]]),
        goals=np.array([[0.0, 2.5, 0.0]]),
        leaders=np.array([True]),
    )
    (want,) = ref.steer(p, readings)
    got = law.steer(p, readings).bounds[0]
    assert 1e-9 < abs(got - want.bound) <= root_tolerance(p, want.bound) < 1e-7
    assert_matches(p, readings)


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_steer_matches_the_reference_with_neighbours_at_the_edges(dim, data):
    """Every range exactly 0, d0, d_m, d_max or d_max + Δr: eq. 3 at 0, balls of radius 0, disks
    that do not hold the origin."""
    p = data.draw(params(costs=("gradient", "gradient", "farthest")))
    assert_matches(p, data.draw(batches(dim, most=6, size=6, edges=True)))


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_steer_matches_the_reference_on_corner_heavy_batches(dim, data):
    p = data.draw(params(bounds=("corner", "corner-all"), costs=("gradient",)))
    assert_matches(p, data.draw(batches(dim, most=10, size=8, min_size=1, clustered=True)))


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data(), deg=st.sampled_from([0.0, 1.0, 12.0, 45.0]))
def test_steer_matches_the_reference_on_large_3d_batches_through_the_corner_screen(data, deg):
    p = Params(bound="corner", angle_error_deg=deg, gain=0.5)
    assert_matches(p, data.draw(batches(3, most=8, size=40, min_size=34)))


@pytest.mark.parametrize("bound", ["strict", "corner", "corner-all", "safe"])
def test_steer_matches_the_reference_on_hand_made_readings(bound):
    parts = [
        reading2([], []),
        reading2([], [], goal=[0.0, 1.0]),
        reading2([12.5, 12.0], [10.0, 40.0]),
        reading2([12.0, 12.0, 12.0], [0.0, 120.0, 240.0]),
        reading2([12.87], [0.0], goal=[1.0, 0.0]),
        reading2([12.87, 3.0], [0.0, 180.0], goal=[1.0, 0.0]),
        reading2([0.0], [90.0]),
        reading_of(np.array([[4.0, 9.0], [-11.0, 2.0], [3.0, -6.0], [12.0, 1.0]])),
    ]
    for speed in (0.3, 3.0, 30.0):
        for gain in (0.07, 0.5):
            assert_matches(Params(bound=bound, leader_speed=speed, gain=gain), Readings.concat(parts, 2))
    parts3 = [
        reading3([], np.zeros((0, 2))),
        reading3([12.87], [[0.0, 0.0]], goal=[0.0, 0.0, 1.0]),
        reading3([12.87], [[0.0, 0.0]], goal=[1.0, 0.0, 0.0]),
        reading3([5.0, 6.0, 7.0], [[0.0, math.pi / 2], [math.pi / 2, math.pi / 2], [0.0, 0.0]]),
        reading3([9.0, 9.0], [[0.0, math.pi / 2], [math.pi, math.pi / 2]]),
    ]
    for speed in (0.3, 3.0, 30.0):
        assert_matches(Params(bound=bound, leader_speed=speed, gain=0.5), Readings.concat(parts3, 3))


@pytest.mark.parametrize("name", ["paper", "paper-3d", "deadlock"])
@pytest.mark.parametrize("noise", ["extreme", "uniform"])
def test_steer_matches_the_reference_on_the_world_model_s_readings(name, noise):
    """The readings the world actually senses (errors at their bounds: zeniths outside [0, π],
    ranges past d_max), stepped by the law, every mode checked against the reference."""
    scenario = builtin(name)
    world = setup(scenario, 5, noise)
    state = initial(scenario, world)
    for tick in range(5):
        readings = observation(world, state).readings
        if tick in ((0,) if scenario.dim == 3 else (0, 4)):
            for bound in ("strict", "corner", "corner-all", "safe"):
                assert_matches(dataclasses.replace(world.params, bound=bound, gain=0.5), readings)
        state = transition(world, state, law.steer(world.params, readings).steps)


# ---------------------------------------------------------------- law.admissible against the reference


def candidate_steps(decisions, readings: Readings, rng: np.random.Generator) -> list[np.ndarray]:
    """The commanded steps, and steps around them: a little longer, twice as long, reversed,
    zero, and random ones of the scale of the bound."""
    steps = decisions.steps
    scale = np.where(np.isfinite(decisions.bounds), decisions.bounds, 1.0)[:, None] + 0.1
    return [
        steps,
        steps * (1 + 1e-6),
        steps * 2.0 + 1e-3,
        -steps,
        np.zeros_like(steps),
        decisions.desired,
        rng.normal(size=steps.shape) * scale,
        rng.normal(size=steps.shape) * 3.0,
    ]


def assert_audit_matches(p: Params, readings: Readings, seed: int) -> None:
    rng = np.random.default_rng(seed)
    plain = ref.readings_of(readings)
    apexes = [ref.apex(r) for r in plain]
    decisions = law.steer(p, readings, corners=True)
    gap = [known_hemisphere_gap(readings, d, bool(f)) for d, f in zip(ref.steer(p, readings), decisions.corners)]
    for steps in candidate_steps(decisions, readings, rng):
        for tolerance in (0.0, 1e-9, -1e-9):
            got = law.admissible(p, readings, steps, tolerance)
            want = ref.admissible(p, readings, steps, tolerance)
            for b, (reading, step) in enumerate(zip(plain, steps)):
                if (not math.isnan(apexes[b]) and abs(apexes[b] - ref.threshold(p)) < APEX_BAND) or gap[b]:
                    continue
                if ref.audit_margin(p, reading, tuple(step), tolerance) < AUDIT_BAND:
                    continue
                assert bool(got[b]) == want[b], (b, step.tolist(), reading, p, tolerance)


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data(), seed=st.integers(0, 1000))
def test_admissible_matches_the_reference(dim, data, seed):
    p = data.draw(params(costs=("gradient",)))
    assert_audit_matches(p, data.draw(batches(dim, most=6, size=6, edges=data.draw(st.booleans()))), seed)


@settings(max_examples=30, deadline=None)
@given(reading=st.integers(2, 3).flatmap(lambda d: single(d, most=4)), seed=st.integers(0, 100))
def test_admissible_matches_the_reference_on_single_readings(reading, seed):
    for bound in ("strict", "corner", "corner-all", "safe"):
        assert_audit_matches(Params(bound=bound, gain=0.5, leader_speed=3.0), reading, seed)


def test_admissible_rejects_steps_of_the_wrong_shape():
    with pytest.raises(ValueError):
        law.admissible(Params(), reading2([12.0], [0.0]), np.zeros((1, 3)))
    with pytest.raises(ValueError):
        law.admissible(Params(), reading2([12.0], [0.0]), np.zeros((2, 2)))
