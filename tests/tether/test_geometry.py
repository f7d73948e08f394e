import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist, squareform

from tether import geometry


def brute_links(x, d):
    dist = squareform(pdist(x))
    i, j = np.nonzero(np.triu(dist <= d, 1))
    return np.stack([i, j], 1)


@pytest.mark.parametrize("dim", [2, 3])
def test_links_match_brute_force(dim):
    x = np.random.default_rng(dim).uniform(0, 50, (200, dim))
    np.testing.assert_array_equal(geometry.links(x, 13.0), brute_links(x, 13.0))


def test_link_at_exactly_d_max_counts():
    x = np.array([[0.0, 0.0], [13.0, 0.0], [26.5, 0.0]])
    assert geometry.links(x, 13.0).tolist() == [[0, 1]]


def test_components_and_lambda2():
    path = np.array([[0, 1], [1, 2], [2, 3]])
    assert geometry.components(4, path)[0] == 1
    # path graph P4: lambda2 = 2 - 2cos(pi/4)
    assert geometry.lambda2(4, path) == pytest.approx(2 - 2 * np.cos(np.pi / 4))
    assert geometry.components(4, path[:2])[0] == 2
    assert geometry.lambda2(4, path[:2]) == 0.0
    complete = np.array([[i, j] for i in range(5) for j in range(i + 1, 5)])
    assert geometry.lambda2(5, complete) == pytest.approx(5.0)


def test_lambda2_sparse_path_agrees_with_dense(monkeypatch):
    grid = np.stack(np.meshgrid(np.arange(20), np.arange(15)), -1).reshape(-1, 2) * 10.0
    x = grid + np.random.default_rng(3).uniform(-1, 1, grid.shape)
    pairs = geometry.links(x, 13.0)
    assert geometry.components(300, pairs)[0] == 1
    dense = geometry.lambda2(300, pairs)
    monkeypatch.setattr(geometry, "DENSE_LAMBDA2_MAX", 10)
    assert geometry.lambda2(300, pairs) == pytest.approx(dense, rel=1e-4)


def test_broken_links():
    before = np.array([[0, 1], [0, 2], [1, 2]])
    after = np.array([[0, 1], [1, 2], [2, 3]])
    assert geometry.broken(4, before, after).tolist() == [[0, 2]]
    assert geometry.broken(4, before, before).shape == (0, 2)
    assert geometry.broken(4, before, np.zeros((0, 2), np.int64)).tolist() == before.tolist()


@pytest.mark.parametrize("seed", range(5))
def test_broken_links_are_the_set_difference(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        x = rng.uniform(0, 30, (int(rng.integers(2, 60)), 2))
        before = geometry.links(x, 8.0)
        after = geometry.links(x + rng.normal(0, 1.5, x.shape), 8.0)
        lost = set(map(tuple, before.tolist())) - set(map(tuple, after.tolist()))
        assert geometry.broken(len(x), before, after).tolist() == sorted(map(list, lost))


@pytest.mark.parametrize("seed", range(4))
def test_component_count_is_scipy_s(seed):
    rng = np.random.default_rng(seed)
    for _ in range(40):
        robots = int(rng.integers(1, 300))
        pairs = rng.integers(0, robots, (int(rng.integers(0, 2 * robots)), 2))
        pairs = np.unique(np.sort(pairs[pairs[:, 0] != pairs[:, 1]], axis=1), axis=0).reshape(-1, 2)
        assert geometry.component_count(robots, pairs) == geometry.components(robots, pairs)[0]
    x = rng.uniform(0, 200, (2000, 2))
    pairs = geometry.links(x, 6.0)
    assert geometry.component_count(2000, pairs) == geometry.components(2000, pairs)[0] > 1


def tree_links(x, d):
    """links() as it was: scipy's k-d tree."""
    if len(x) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    found = cKDTree(x).query_pairs(d, output_type="ndarray").astype(np.int64)
    return found[np.lexsort((found[:, 1], found[:, 0]))].reshape(-1, 2)


def definition_links(x, d):
    """Every pair with √((Δ₀² + Δ₁²) + Δ₂²) ≤ d, in float64, by brute force in numpy."""
    i, j = np.triu_indices(len(x), 1)
    gaps = x[i] - x[j]
    square = gaps[:, 0] * gaps[:, 0]
    for k in range(1, x.shape[1]):
        square = square + gaps[:, k] * gaps[:, k]
    close = np.sqrt(square) <= d
    return np.stack([i[close], j[close]], 1).astype(np.int64)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("grid", [False, True])
def test_links_are_the_k_d_tree_s(dim, grid, monkeypatch):
    """Both paths (every pair; the grid) against scipy's k-d tree, from 0 to thousands of points."""
    monkeypatch.setattr(geometry, "BRUTE_FORCE_MAX", 1 if grid else 10**9)
    rng = np.random.default_rng(10 + dim)
    for n in (0, 1, 2, 3, 10, 64, 129, 500, 3000):
        for spread in (0.5, 4.0, 30.0) if n <= 500 else (4.0, 30.0):  # 3000 packed: 4.5 million links
            x = rng.uniform(-1, 1, (n, dim)) * spread * max(n, 1) ** (1 / dim) + rng.uniform(-1e3, 1e3)
            got = geometry.links(x, 13.0)
            assert got.dtype == np.int64 and got.shape == (len(got), 2)
            np.testing.assert_array_equal(got, tree_links(x, 13.0))


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("grid", [False, True])
def test_links_at_exactly_d_max_are_links(dim, grid, monkeypatch):
    """On a lattice of step d_max the axis neighbours are exactly d_max apart: links; diagonals
    are not. With points moved by d_max along an axis from random points, whatever the rounding,
    the computed distance decides, as in the definition."""
    monkeypatch.setattr(geometry, "BRUTE_FORCE_MAX", 1 if grid else 10**9)
    side = 7 if dim == 2 else 4
    lattice = np.stack(np.meshgrid(*[np.arange(side)] * dim, indexing="ij"), -1).reshape(-1, dim) * 13.0
    got = geometry.links(lattice, 13.0)
    assert len(got) == dim * side ** (dim - 1) * (side - 1)
    np.testing.assert_array_equal(got, definition_links(lattice, 13.0))
    np.testing.assert_array_equal(got, tree_links(lattice, 13.0))
    rng = np.random.default_rng(dim)
    for d in (13.0, 0.1, 1 / 3):
        base = rng.uniform(0, 40 * d, (150, dim))
        axes = rng.integers(0, dim, 150)
        moved = base.copy()
        moved[np.arange(150), axes] += d
        x = np.concatenate([base, moved])
        np.testing.assert_array_equal(geometry.links(x, d), definition_links(x, d))


def test_links_of_odd_inputs():
    x = np.random.default_rng(0).uniform(0, 30, (300, 2))
    np.testing.assert_array_equal(geometry.links(x, -1.0), np.zeros((0, 2)))
    np.testing.assert_array_equal(geometry.links(x, float("nan")), np.zeros((0, 2)))
    same = np.repeat(x[:150], 2, axis=0)  # coincident points: 0 apart, within d_max = 0
    np.testing.assert_array_equal(geometry.links(same, 0.0), np.stack([np.arange(0, 300, 2), np.arange(1, 300, 2)], 1))
    far = x.copy()
    far[0] = [1e15, -1e15]  # more cells along an axis than the grid rounds safely with: the k-d tree
    np.testing.assert_array_equal(geometry.links(far, 13.0), definition_links(far, 13.0))
    far = np.random.default_rng(1).uniform(0, 30, (300, 3))
    far[0] = [1e8, -1e8, 1e8]  # cells beyond int64 keys: the k-d tree
    np.testing.assert_array_equal(geometry.links(far, 13.0), definition_links(far, 13.0))
    far[1] = [np.nan, 0.0, 0.0]  # a position that is not finite is within d_max of none
    far[2] = [np.inf, 0.0, 0.0]
    for n in (20, 300):
        with np.errstate(invalid="ignore"):
            expected = definition_links(far[:n], 13.0)
        assert not np.isin(expected, [1, 2]).any()
        np.testing.assert_array_equal(geometry.links(far[:n], 13.0), expected)
    for dim in (1, 4):  # neither 2D nor 3D: the k-d tree
        y = np.random.default_rng(dim).uniform(0, 30, (200, dim))
        np.testing.assert_array_equal(geometry.links(y, 5.0), definition_links(y, 5.0))
    np.testing.assert_array_equal(geometry.links(x.tolist(), 13), definition_links(x, 13.0))


def test_component_count_takes_links_in_any_order():
    rng = np.random.default_rng(1)
    for _ in range(30):
        robots = int(rng.integers(1, 400))
        pairs = rng.integers(0, robots, (int(rng.integers(0, robots)), 2))
        assert geometry.component_count(robots, pairs) == geometry.components(robots, pairs)[0]
    with pytest.raises(ValueError):
        geometry.component_count(3, np.array([[0, 3]]))


def test_length_is_numpy_s_norm():
    v = np.random.default_rng(2).normal(size=(1000, 3)) * 10.0 ** np.arange(-3, 3).repeat(500)[:1000, None]
    assert all(geometry.length(row) == float(np.linalg.norm(row)) for row in v)
