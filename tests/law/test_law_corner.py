"""The corner test (Definition 4, eq. 9) of tether.law.corner: the 2D largest-gap apex, the 3D cone
apex of the least-distance program, the 3D screen (`_screen`, `_corners_3d`) against the program, and
both against the brute-force reference of law_reference.py."""

from __future__ import annotations

import math

import law_reference as ref
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from law_strategies import reading2, reading3, unit

from tether import law
from tether.law import corner
from tether.law.rows import unit_directions
from tether.params import Params
from tether.readings import Readings

P = Params()


def holder(sets: list[np.ndarray], dim: int) -> Readings:
    """A batch whose readings own the rows of `sets`: in 2D their bearings are the rows' angles
    atan2(y, x) (corners() reads 2D bearings); in 3D the rows are passed to corners() as directions."""
    counts = [len(s) for s in sets]
    total = sum(counts)
    rows = np.vstack(sets) if sets else np.zeros((0, dim))
    bearings = np.arctan2(rows[:, 1], rows[:, 0])[:, None] if dim == 2 else np.zeros((total, 2))
    return Readings(
        dim,
        np.concatenate([[0], np.cumsum(counts)]),
        np.zeros(total),
        bearings,
        np.zeros((len(sets), dim)),
        np.zeros(len(sets), dtype=bool),
    )


def flags(sets: list[np.ndarray], params: Params = P) -> list[bool]:
    dim = sets[0].shape[1]
    rows = np.vstack(sets) if sets else np.zeros((0, dim))
    return corner.corners(holder(sets, dim), rows, params).tolist()


def is_corner(x: np.ndarray, params: Params = P) -> bool:
    return flags([np.asarray(x, float)], params)[0]


def apex2(x: np.ndarray) -> float:
    return float(corner.apex_2d(holder([x], 2), np.arctan2(x[:, 1], x[:, 0])[:, None])[0])


def test_threshold_is_180_minus_the_angle_error_less_the_slack():
    assert corner.threshold(P) == math.pi - P.angle_error - corner.SLACK
    assert 0 < corner.SLACK <= 1e-12


# ---------------------------------------------------------------- 2D


def test_corner_2d_wraps_around_pi():
    x = np.stack([unit(170.0), unit(-170.0)])
    assert apex2(x) == pytest.approx(math.radians(20.0))
    assert is_corner(x)
    wide = np.stack([unit(100.0), unit(170.0), unit(-170.0), unit(-100.0)])
    assert apex2(wide) == pytest.approx(math.radians(160.0))
    assert is_corner(wide)


def test_corner_2d_threshold():
    threshold = 180.0 - P.angle_error_deg
    assert not is_corner(np.stack([unit(0.0), unit(threshold)]))  # exactly at 180° − Δθ
    assert is_corner(np.stack([unit(0.0), unit(threshold - 1e-6)]))
    assert not is_corner(np.stack([unit(0.0), unit(threshold + 1.0)]))
    assert not is_corner(np.stack([unit(a) for a in (0.0, 120.0, 240.0)]))
    assert not is_corner(np.stack([unit(-80.0), unit(80.0), unit(175.0)]))  # 80..-80 through 175 spans 200°
    # the same through the law, from bearings
    assert not law.steer(P, reading2([10.0, 10.0], [0.0, threshold]), corners=True).corners[0]
    assert law.steer(P, reading2([10.0, 10.0], [0.0, threshold - 1e-6]), corners=True).corners[0]


def test_apex_2d_of_equal_bearings_and_of_no_rows():
    assert apex2(np.array([[0.0, 0.0], [1.0, 0.0]])) == 0.0  # (a row of range 0 has its bearing's direction)
    assert corner.apex_2d(holder([np.zeros((0, 2))], 2), np.zeros((0, 1))).tolist() == [0.0]
    bearings = np.array([[-3.0], [3.0], [3.0 + 2 * math.pi]])  # 3 and 3 + 2π: one direction; -3 across π
    assert corner.apex_2d(holder([np.ones((3, 2))], 2), bearings)[0] == pytest.approx(2 * math.pi - 6.0)


def test_corner_single_and_none():
    assert is_corner(np.array([[3.0, -4.0]]))
    assert is_corner(np.array([[0.0, 0.0, -2.0]]))
    assert flags([np.zeros((0, 2))]) == [False]
    assert flags([np.zeros((0, 3))]) == [False]
    assert law.steer(P, reading2([12.0], [33.0]), corners=True).corners.tolist() == [True]
    assert law.steer(P, reading3([], np.zeros((0, 2))), corners=True).corners.tolist() == [False]


def test_2d_corners_equal_the_reference_gap():
    rng = np.random.default_rng(5)
    sets, bearings = [], []
    for _ in range(300):
        angles = rng.uniform(-math.pi, math.pi, int(rng.integers(1, 7))) * rng.choice([0.1, 0.5, 1.0])
        bearings.append([(a,) for a in angles])
        sets.append(unit_directions(angles[:, None]))
    expected = [ref.apex_2d(b) < ref.threshold(P) for b in bearings]
    assert flags(sets) == expected
    assert 0 < sum(expected) < len(expected)


# ---------------------------------------------------------------- 3D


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
    assert corner.cone_apex(narrow * 7.0) == pytest.approx(math.radians(80.0), abs=1e-9)
    assert is_corner(narrow)
    edge = _cone(axis, math.radians((180.0 - P.angle_error_deg) / 2 - 0.01))
    assert is_corner(edge)
    past = _cone(axis, math.radians((180.0 - P.angle_error_deg) / 2 + 0.01))
    assert not is_corner(past)
    assert not is_corner(np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]))
    assert not is_corner(np.vstack([np.eye(3), -np.ones((1, 3))]))
    assert corner.cone_apex(np.eye(3)) == pytest.approx(2 * math.acos(1 / math.sqrt(3)))
    assert corner.cone_apex(np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])) == math.pi  # a zero row
    for rows in (narrow, edge, past, np.eye(3)):
        assert corner.cone_apex(rows) == pytest.approx(ref.apex_3d([tuple(u / np.linalg.norm(u)) for u in rows]))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-math.pi, math.pi), min_size=1, max_size=6))
@example(angles=[0.0, 1.192092896e-07])  # found by hypothesis: 2.38e-7 against 1.19e-7
def test_corner_3d_agrees_with_2d_in_a_plane(angles):
    """The 3D apex is 2·acos of the cone's cosine, which near an apex of 0 is ill-conditioned: k
    ulps of error in the cosine are √(2k·1.1e-16) in the half-angle (16 ulps: 6e-8). Corner
    decisions compare the apex with thresholds near π, where acos is well conditioned."""
    flat = unit_directions(np.array(angles)[:, None])
    apex_flat = apex2(flat)
    apex_3d = corner.cone_apex(np.hstack([flat, np.zeros((len(flat), 1))]))
    if apex_flat < math.pi - 1e-5:
        assert apex_3d == pytest.approx(apex_flat, abs=1e-6 if apex_flat < 1e-3 else 1e-7)
    else:
        assert apex_3d >= math.pi - 1e-5


@pytest.mark.parametrize("deficit", [1e-6, 1e-8])
def test_cone_apex_reads_pi_within_its_resolution_of_a_hemisphere(deficit):
    """corner.RESOLUTION: closer than that to π the program answers π, no corner, the safe side
    (eq. 3 applies), although the apex is below a Δθ = 0 threshold; 2D is exact there."""
    assert deficit < corner.RESOLUTION
    half = (math.pi - deficit) / 2
    pair = np.array([[math.cos(half), math.sin(half), 0.0], [math.cos(half), -math.sin(half), 0.0]])
    assert ref.apex_3d([tuple(u) for u in pair]) == pytest.approx(math.pi - deficit, abs=1e-12)
    assert apex2(pair[:, :2]) == pytest.approx(math.pi - deficit, abs=1e-12)  # 2D is exact
    exact = Params(angle_error_deg=0.0)
    assert corner.cone_apex(pair) == math.pi
    assert not is_corner(pair, exact)


def test_cone_apex_is_exact_a_little_further_from_a_hemisphere():
    """Where the known discrepancy ends: 3e-6 short of π the program is right to 1e-9 (its error
    grows toward π: ~1e-15 at 0.2 rad short, ~1e-12 at 1e-4, ~2e-10 at 3e-6)."""
    half = (math.pi - 3e-6) / 2
    pair = np.array([[math.cos(half), math.sin(half), 0.0], [math.cos(half), -math.sin(half), 0.0]])
    assert corner.cone_apex(pair) == pytest.approx(math.pi - 3e-6, abs=1e-9)
    assert is_corner(pair, Params(angle_error_deg=0.0))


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
def test_3d_corner_screen_agrees_with_the_cone_program_and_the_reference(deg):
    """corners() decides 3D corners by the Frank–Wolfe screen and the cone program for the rest
    (on 302 readings at once); the answer must equal
    cone_apex < threshold on every reading, including cones right at the threshold and sets spanning
    more than a hemisphere, and the reference's brute-force apex away from the threshold."""
    params = Params(angle_error_deg=deg)
    threshold = corner.threshold(params)
    rng = np.random.default_rng(int(deg))
    sets = []
    for _ in range(300):
        count = int(rng.integers(1, 9))
        half = threshold / 2 + rng.choice([-0.3, -1e-6, -1e-10, 0.0, 1e-10, 1e-6, 0.3, 1.0])
        sets.append(_units3(rng, count, rng.normal(size=3), max(half, 0.0)) * rng.uniform(0.5, 12.0))
    sets.append(np.zeros((1, 3)))
    sets.append(np.vstack([np.eye(3), np.zeros((1, 3))]))
    got = flags(sets, params)
    assert got == [corner.cone_apex(s) < threshold for s in sets]
    assert 0 < sum(got) < len(got) - 2  # both answers were exercised
    for s, flag in zip(sets[:-2], got):
        apex = ref.apex_3d([tuple(u / np.linalg.norm(u)) for u in s])
        if abs(apex - ref.threshold(params)) > 1e-9 and apex < math.pi - 2.5e-6:  # (the known gap: see above)
            assert flag == (apex < ref.threshold(params)), (s.tolist(), apex)


def screen(sets: np.ndarray, limit: float) -> np.ndarray:
    """`corner._screen` on equal-sized sets of unit rows (S, M, 3), one segment each."""
    offsets = np.arange(len(sets) + 1) * sets.shape[1]
    return corner._screen(offsets, np.ascontiguousarray(sets.reshape(-1, 3)), limit, corner.WIDE_ITERATIONS)


@settings(max_examples=40, deadline=None)
@given(
    count=st.integers(2, 8),
    seed=st.integers(0, 10_000),
    deg=st.sampled_from([0.0, 12.0, 45.0, 89.0]),
    spread=st.sampled_from([0.2, 1.0, 1.5, 3.2]),
)
def test_the_screen_only_ever_says_no_corner_when_sure(count, seed, deg, spread):
    """`_screen` marks a set wide only when a convex combination of its directions is shorter than
    cos(threshold/2) − SCREEN_MARGIN: then the reference's cone is at least the threshold."""
    rng = np.random.default_rng(seed)
    threshold = corner.threshold(Params(angle_error_deg=deg))
    sets = np.stack([_units3(rng, count, rng.normal(size=3), spread / 2) for _ in range(32)])
    wide = screen(sets, math.cos(threshold / 2) - corner.SCREEN_MARGIN)
    for units, is_wide in zip(sets, wide):
        if is_wide:
            assert ref.cone_cosine([tuple(u) for u in units]) < math.cos(threshold / 2)


def test_the_screen_finds_sets_that_surround_the_origin():
    sets = np.stack([np.vstack([np.eye(3), -np.eye(3)]), _cone(np.array([0.0, 0.0, 1.0]), 0.1, 6)])
    assert screen(sets, 0.5).tolist() == [True, False]
    assert screen(sets, 0.0).tolist() == [False, False]  # no limit: never sure


def test_the_apex_s_wrap_is_python_s_float_modulo_bit_for_bit():
    """corner._wrap (no fmod within a turn of 0) against Python's `%`, at the edges and at random."""
    from tether.law.corner import _wrap

    full = 2.0 * math.pi
    edges = [0.0, -0.0, full, -full, math.nextafter(full, 0), -math.nextafter(full, 0), 1e-300, -1e-300]
    edges += [math.pi, -math.pi, 3 * full, -3 * full + 0.1, math.inf, -math.inf, math.nan]
    values = edges + np.random.default_rng(0).uniform(-3 * full, 3 * full, 20000).tolist()
    for value in values:
        assert np.float64(_wrap(value, full)).tobytes() == np.float64(value % full).tobytes(), value
