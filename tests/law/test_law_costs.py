"""The exact minimisers of tether.law.costs: the nearest minimiser of cost (4) (§V: one neighbour,
two, three or more) and the centre of the smallest enclosing ball (§III's max-distance cost), on
closed forms, against grids and brute force, and through law.steer."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from law_strategies import reading2, reading_of, single, unit

from tether import law
from tether.law.costs import exact_target, farthest_target, spacing_cost
from tether.law.rows import unit_directions
from tether.params import Params

P = Params()
D0 = P.d0


# ---------------------------------------------------------------- exact minimiser of (4)


@pytest.mark.parametrize("distance", [12.0, 3.0, D0])
def test_exact_one_neighbour_moves_along_the_line_to_d0(distance):
    x = np.array([distance * unit(30.0)])
    target = exact_target(x, D0)
    np.testing.assert_allclose(target, (distance - D0) * unit(30.0), atol=1e-12)
    assert np.linalg.norm(target - x[0]) == pytest.approx(D0)
    x3 = np.array([[0.0, 0.0, distance]])
    np.testing.assert_allclose(exact_target(x3, D0), [0.0, 0.0, distance - D0], atol=1e-12)


def test_exact_one_neighbour_on_the_robot_and_none():
    np.testing.assert_allclose(exact_target(np.zeros((1, 2)), D0), [D0, 0.0])
    assert exact_target(np.zeros((0, 3)), D0).tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError):
        exact_target(np.zeros((2, 4)), D0)


@pytest.mark.parametrize("half", [D0, D0 + 2.0])
@pytest.mark.parametrize("dim", [2, 3])
def test_exact_two_neighbours_at_least_2d0_apart_is_the_midpoint(half, dim):
    p = np.zeros(dim)
    p[0], p[1] = -half, 3.0
    q = p.copy()
    q[0] = half
    np.testing.assert_allclose(exact_target(np.array([p, q]), D0), (p + q) / 2, atol=1e-12)


def test_exact_two_close_neighbours_2d_nearest_symmetric_point():
    x = np.array([[-3.0, 5.0], [3.0, 5.0]])
    height = math.sqrt(D0**2 - 9.0)
    np.testing.assert_allclose(exact_target(x, D0), [0.0, 5.0 - height], atol=1e-12)
    np.testing.assert_allclose(exact_target(x[::-1], D0), [0.0, 5.0 - height], atol=1e-12)
    below = np.array([[-3.0, -5.0], [3.0, -5.0]])
    np.testing.assert_allclose(exact_target(below, D0), [0.0, -5.0 + height], atol=1e-12)
    assert spacing_cost(exact_target(x, D0), x, D0) == pytest.approx(0.0, abs=1e-20)


def test_exact_two_close_neighbours_3d_nearest_point_of_the_circle():
    p, q = np.array([1.0, -2.0, 4.0]), np.array([5.0, 1.0, 6.0])
    target = exact_target(np.array([p, q]), D0)
    mid, axis = (p + q) / 2, (q - p) / np.linalg.norm(q - p)
    radius = math.sqrt(D0**2 - (np.linalg.norm(q - p) / 2) ** 2)
    assert np.linalg.norm(target - p) == pytest.approx(D0)
    assert np.linalg.norm(target - q) == pytest.approx(D0)
    assert (target - mid) @ axis == pytest.approx(0.0, abs=1e-12)
    e1 = np.cross(axis, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    t = np.linspace(0, 2 * np.pi, 20001)
    circle = mid + radius * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
    assert np.linalg.norm(target) <= np.linalg.norm(circle, axis=1).min() + 1e-9  # the nearest of the circle


def test_exact_two_close_neighbours_3d_robot_on_the_axis_is_deterministic():
    x = np.array([[-3.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    target = exact_target(x, D0)
    assert target[0] == pytest.approx(0.0, abs=1e-12)
    assert np.linalg.norm(target) == pytest.approx(math.sqrt(D0**2 - 9.0))
    assert exact_target(x[::-1], D0).tobytes() == target.tobytes()


def test_exact_three_neighbours_at_d0_from_a_known_point_2d():
    centre = np.array([1.5, -2.0])
    x = centre + D0 * np.stack([unit(a) for a in (10.0, 130.0, 250.0)])
    target = exact_target(x, D0)
    np.testing.assert_allclose(target, centre, atol=1e-8)
    assert spacing_cost(target, x, D0) == pytest.approx(0.0, abs=1e-14)


def test_exact_four_neighbours_at_d0_from_a_known_point_3d():
    centre = np.array([2.0, -1.0, 0.5])
    tetra = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / math.sqrt(3)
    x = centre + D0 * tetra
    target = exact_target(x, D0)
    np.testing.assert_allclose(target, centre, atol=1e-8)
    assert spacing_cost(target, x, D0) == pytest.approx(0.0, abs=1e-14)


def test_exact_three_neighbours_beats_a_grid():
    x = np.array([[4.0, 9.0], [-11.0, 2.0], [3.0, -6.0], [12.0, 1.0]])
    target = exact_target(x, D0)
    grid = np.mgrid[-30:30:0.2, -30:30:0.2].reshape(2, -1).T
    grid_costs = ((np.linalg.norm(grid[:, None] - x[None], axis=2) - D0) ** 2).sum(axis=1)
    assert spacing_cost(target, x, D0) <= grid_costs.min() + 1e-9
    assert exact_target(x[[2, 0, 3, 1]], D0).tobytes() == target.tobytes()


def test_exact_symmetric_tie_goes_to_the_nearest_minimum():
    # three collinear neighbours: two mirror minima; the robot sits off the line on one side
    x = np.array([[-6.0, 2.0], [0.0, 2.0], [6.0, 2.0]])
    target = exact_target(x, D0)
    mirror = target * np.array([1.0, -1.0]) + np.array([0.0, 4.0])
    assert spacing_cost(target, x, D0) == pytest.approx(spacing_cost(mirror, x, D0))
    assert np.linalg.norm(target) < np.linalg.norm(mirror)


def test_spacing_cost_is_cost_4():
    x = np.array([[3.0, 4.0], [0.0, -2.0]])
    assert spacing_cost(np.zeros(2), x, D0) == pytest.approx((5.0 - D0) ** 2 + (2.0 - D0) ** 2)


@settings(max_examples=30, deadline=None)
@given(single(2, most=6, clustered=False, leader=False))
def test_exact_target_is_no_worse_than_obvious_points(reading):
    x = reading.ranges[:, None] * unit_directions(reading.bearings)
    if len(x) == 0:
        return
    target = exact_target(x, D0)
    cost = spacing_cost(target, x, D0)
    for candidate in (np.zeros(2), x.mean(axis=0), *x):
        assert spacing_cost(candidate, x, D0) + 1e-9 >= cost
    np.testing.assert_array_equal(law.steer(Params(cost="exact", bound="corner-all"), reading).desired[0], target)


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
    tetra = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) + [3.0, 0.0, -2.0]
    inner = np.array([[3.0, 0.0, -2.0], [3.5, 0.2, -1.9]])
    np.testing.assert_allclose(farthest_target(np.vstack([tetra, inner])), [3.0, 0.0, -2.0], atol=1e-12)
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


@settings(max_examples=50, deadline=None)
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


# ---------------------------------------------------------------- through the law


def test_the_leader_ignores_the_cost():
    reading = reading2([5.0, 6.0], [80.0, 100.0], goal=unit(-90.0))
    for cost in ("gradient", "exact", "farthest"):
        np.testing.assert_allclose(law.steer(Params(cost=cost), reading).desired[0], P.leader_speed * unit(-90.0))


def test_followers_desire_the_exact_targets_of_their_own_neighbours():
    x = np.array([[4.0, 9.0], [-11.0, 2.0], [3.0, -6.0], [12.0, 1.0]])
    reading = reading_of(x)
    seen = reading.ranges[:, None] * unit_directions(reading.bearings)
    exact = law.steer(Params(cost="exact", bound="corner-all"), reading).desired[0]
    farthest = law.steer(Params(cost="farthest", bound="corner-all"), reading).desired[0]
    np.testing.assert_allclose(exact, exact_target(seen, D0), atol=1e-12)
    np.testing.assert_allclose(farthest, farthest_target(seen), atol=1e-12)
    np.testing.assert_allclose(farthest, farthest_target(x), atol=1e-9)
