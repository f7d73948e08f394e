"""Ground-truth geometry, shared by the world's sensing and the monitor's check so they cannot
drift apart: links (pairs within d_max), components, algebraic connectivity, broken links.
Neighbour search uses a k-d tree: O(N log N + links), never O(N²)."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, laplacian
from scipy.spatial import cKDTree

DENSE_LAMBDA2_MAX = 256  # above this, sparse shift-invert is faster (micro.json's `lambda2`)


def links(positions: np.ndarray, d_max: float) -> np.ndarray:
    """All pairs (i, j), i < j, with ‖X_i − X_j‖ ≤ d_max, as an (L, 2) int64 array sorted by (i, j)."""
    positions = np.asarray(positions, dtype=float)
    if len(positions) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    found = cKDTree(positions).query_pairs(d_max, output_type="ndarray")
    codes = found[:, 0].astype(np.int64) * len(positions) + found[:, 1]  # sorted codes: (i, j) order
    codes.sort()
    return np.stack([codes // len(positions), codes % len(positions)], axis=1)


def adjacency(robots: int, pairs: np.ndarray):
    ones = np.ones(len(pairs))
    a = coo_matrix((ones, (pairs[:, 0], pairs[:, 1])), shape=(robots, robots))
    return (a + a.T).tocsr()


def components(robots: int, pairs: np.ndarray) -> tuple[int, np.ndarray]:
    """Number of connected components of the link graph and each robot's component label."""
    if robots == 0:
        return 0, np.zeros(0, dtype=np.int64)
    count, labels = connected_components(adjacency(robots, pairs), directed=False)
    return int(count), labels


def component_count(robots: int, pairs: np.ndarray) -> int:
    """`components(robots, pairs)[0]` without a sparse matrix: each link hooks the larger of its
    ends' roots under the smaller, then pointers jump to their roots, until no link joins two
    roots (a few rounds on a swarm's graph; micro.json's `geometry` times it against scipy's)."""
    parent = np.arange(robots)
    i, j = pairs[:, 0], pairs[:, 1]
    while True:
        a, b = parent[i], parent[j]
        apart = a != b
        if not apart.any():
            return int(np.count_nonzero(parent == np.arange(robots)))
        a, b, i, j = a[apart], b[apart], i[apart], j[apart]
        np.minimum.at(parent, np.maximum(a, b), np.minimum(a, b))  # a root only ever points lower
        while True:
            up = parent[parent]
            if np.array_equal(up, parent):
                break
            parent = up


def lambda2(robots: int, pairs: np.ndarray) -> float:
    """Algebraic connectivity: the second-smallest eigenvalue of the link graph's Laplacian
    (0 exactly when the group is disconnected). Small groups: one dense eigendecomposition;
    larger ones: sparse shift-invert Lanczos near 0, about O(N^1.2) on these planar-like graphs."""
    if robots < 2:
        return 0.0
    if component_count(robots, pairs) > 1:
        return 0.0
    lap = laplacian(adjacency(robots, pairs))
    if robots <= DENSE_LAMBDA2_MAX:
        return float(max(0.0, np.linalg.eigvalsh(lap.toarray())[1]))
    from scipy.sparse.linalg import ArpackError, eigsh, lobpcg

    try:  # the shift below 0 keeps L - σI positive definite, so its factorisation always exists
        values = eigsh(lap.astype(float).tocsc(), k=2, sigma=-1e-2, which="LM", return_eigenvectors=False, tol=1e-10)
        return float(max(0.0, np.sort(values)[1]))
    except ArpackError:  # pragma: no cover (did not converge): the slower, sturdier solver
        x = np.random.default_rng(0).standard_normal((robots, 1))
        ones = np.ones((robots, 1)) / np.sqrt(robots)
        values, _ = lobpcg(lap.astype(float), x, Y=ones, largest=False, tol=1e-8, maxiter=2000)
        return float(max(0.0, values[0]))


def pair_codes(robots: int, pairs: np.ndarray) -> np.ndarray:
    return pairs[:, 0] * robots + pairs[:, 1]


def broken(robots: int, before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Links present in `before` and missing in `after`, as an (B, 2) array; both sorted by (i, j),
    as links() gives them."""
    was, now = pair_codes(robots, before), pair_codes(robots, after)
    if not len(now):
        lost = was
    else:
        lost = was[now[np.minimum(np.searchsorted(now, was), len(now) - 1)] != was]
    return np.stack([lost // robots, lost % robots], axis=1).astype(np.int64)


def is_connected(positions: np.ndarray, d_max: float) -> bool:
    return component_count(len(positions), links(positions, d_max)) <= 1
