import numpy as np
import pytest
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
