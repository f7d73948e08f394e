"""Ground-truth geometry, shared by the world's sensing and the monitor's check so they cannot
drift apart: links (pairs within d_max), components, algebraic connectivity, broken links.
Neighbour search uses a uniform grid: O(N log N + links), never O(N²) beyond a few points; links,
components and breaks are compiled with numba, as the law's kernels are."""

from __future__ import annotations

import math

import numpy as np

from tether.compiled import compiled

DENSE_LAMBDA2_MAX = 256  # above this, sparse shift-invert is faster (micro.json's `lambda2`)


BRUTE_FORCE_MAX = 128
"""Up to this many points, links() tests every pair; above, only those in neighbouring grid cells."""
GRID_SLACK = 1e-6
"""A grid cell is d_max·(1 + GRID_SLACK) wide, so rounding in a cell's index never puts two points
within d_max more than one cell apart, with fewer than GRID_AXIS cells along each axis."""
GRID_AXIS = 2**30
KEY_SPACE = 2**62
"""The grid's cells must number fewer than this (int64 keys); otherwise links() uses a k-d tree."""


def length(vector: np.ndarray) -> float:
    """‖v‖ of a float vector: np.linalg.norm's value (√ of the dot product), without its overhead."""
    return math.sqrt(float(vector.dot(vector)))


@compiled
def _distance(a, i, b, j):
    """‖a_i − b_j‖ in 2D or 3D, as √((Δ₀² + Δ₁²) + Δ₂²) (unrolled: a loop here costs 20×)."""
    g0, g1 = a[i, 0] - b[j, 0], a[i, 1] - b[j, 1]
    square = g0 * g0 + g1 * g1
    if a.shape[1] == 3:
        g2 = a[i, 2] - b[j, 2]
        square += g2 * g2
    return math.sqrt(square)


@compiled
def _all_pairs(positions, d_max, found):
    """Every pair within d_max, in (i, j) order, into `found` while it has room; their count."""
    n, count = positions.shape[0], 0
    for i in range(n):
        for j in range(i + 1, n):
            if _distance(positions, i, positions, j) <= d_max:
                if count < found.shape[0]:
                    found[count, 0], found[count, 1] = i, j
                count += 1
    return count


@compiled
def _brute_links(positions, d_max):
    found = np.empty((16 * positions.shape[0], 2), dtype=np.int64)
    count = _all_pairs(positions, d_max, found)
    if count > found.shape[0]:  # a dense cloud: once more, with room for all (a buffer grown in
        found = np.empty((count, 2), dtype=np.int64)  # the loop would make the loop 40× slower)
        _all_pairs(positions, d_max, found)
    return found[:count].copy()


@compiled
def _codes(found, count, n):
    """The first `count` pairs of `found` as codes i·n + j, i < j."""
    codes = np.empty(count, dtype=np.int64)
    for p in range(count):
        a, b = found[p, 0], found[p, 1]
        codes[p] = min(a, b) * n + max(a, b)
    return codes


@compiled
def _pairs(codes, n):
    """Codes i·n + j as pairs (i, j)."""
    out = np.empty((codes.shape[0], 2), dtype=np.int64)
    for p in range(codes.shape[0]):
        i = codes[p] // n
        out[p, 0], out[p, 1] = i, codes[p] - i * n
    return out


@compiled
def _cell_pairs(x, order, keys, cells, d_max, found):
    """The pairs within d_max of the points x sorted by cell key (`order`: their indices), into
    `found` while it has room; their count. Each cell's points against its own and against the
    neighbouring cells of higher key, so each pair once: the next cell along the last axis, and
    the runs of three cells along it in the rows of higher key, found by binary search."""
    n, dim = x.shape
    last = cells[dim - 1]
    rows = 3 ** (dim - 1)  # offsets −1, 0, 1 along every axis but the last; row r > rows // 2 is above
    count, start = 0, 0
    while start < n:
        key = keys[start]
        end = start
        while end < n and keys[end] == key:
            end += 1
        cell, rest = key // last, key % last
        for r in range(rows // 2, rows):
            if r == rows // 2:  # own row: own cell from the next point on, then the next cell
                lo = start
                hi = end if rest + 1 == last else np.searchsorted(keys, key + 1, side="right")
            else:
                above, code, inside, scale = 0, r, True, 1
                for k in range(dim - 2, -1, -1):  # the row's offset in keys, last axis first
                    offset = code % 3 - 1
                    code //= 3
                    c = (cell // scale) % cells[k] + offset
                    inside = inside and 0 <= c < cells[k]
                    above += offset * scale
                    scale *= cells[k]
                if not inside:
                    continue
                row = (cell + above) * last
                lo = np.searchsorted(keys, row + max(rest - 1, 0), side="left")
                hi = np.searchsorted(keys, row + min(rest + 1, last - 1), side="right")
            if count + (end - start) * (hi - lo) < found.shape[0]:  # room for all: branch-free, 2× faster
                for p in range(start, end):
                    for q in range(max(lo, p + 1), hi):
                        found[count, 0], found[count, 1] = order[p], order[q]  # (min() here: 10× slower)
                        count += _distance(x, p, x, q) <= d_max
                continue
            for p in range(start, end):
                for q in range(max(lo, p + 1), hi):
                    if _distance(x, p, x, q) <= d_max:
                        if count < found.shape[0]:
                            found[count, 0], found[count, 1] = order[p], order[q]
                        count += 1
        start = end
    return count


@compiled
def _grid_keys(positions, d_max):
    """Each point's key, the row-major index of its grid cell, and the cells along each axis; None
    if the cells are too many for the grid. The positions are finite."""
    n, dim = positions.shape
    width = d_max * (1.0 + GRID_SLACK)
    low, cells = positions[0].copy(), np.ones(dim, dtype=np.int64)
    high = low.copy()
    total = 1.0
    for k in range(dim):
        for i in range(n):
            value = positions[i, k]
            low[k] = min(low[k], value)
            high[k] = max(high[k], value)
        span = math.floor((high[k] - low[k]) / width) + 1.0
        if not span < GRID_AXIS:
            return None
        cells[k] = int(span)
        total *= span
    if not total < KEY_SPACE:
        return None
    keys = np.empty(n, dtype=np.int64)
    for i in range(n):
        key = 0
        for k in range(dim):
            c = math.floor((positions[i, k] - low[k]) / width)  # an int, in numba as in Python
            key = key * cells[k] + min(max(c, 0), cells[k] - 1)
        keys[i] = key
    return keys, cells


@compiled
def _grid_links(positions, d_max, keys, order, cells):
    """The pairs of the points sorted by key (`order`), as unsorted codes."""
    n = positions.shape[0]
    x, keys = positions[order], keys[order]
    found = np.empty((16 * n, 2), dtype=np.int64)
    count = _cell_pairs(x, order, keys, cells, d_max, found)
    if count > found.shape[0]:
        found = np.empty((count, 2), dtype=np.int64)
        _cell_pairs(x, order, keys, cells, d_max, found)
    return _codes(found, count, n)


def _tree_links(positions: np.ndarray, d_max: float) -> np.ndarray:
    from scipy.spatial import cKDTree  # scipy only where it is needed: a process's start-up

    found = cKDTree(positions).query_pairs(d_max * (1 + GRID_SLACK), output_type="ndarray").astype(np.int64)
    gaps = positions[found[:, 1]] - positions[found[:, 0]]
    square = gaps[:, 0] * gaps[:, 0]
    for k in range(1, positions.shape[1]):
        square += gaps[:, k] * gaps[:, k]
    found = found[np.sqrt(square) <= d_max]
    return found[np.lexsort((found[:, 1], found[:, 0]))].reshape(-1, 2)


def links(positions: np.ndarray, d_max: float) -> np.ndarray:
    """All pairs (i, j), i < j, with ‖X_i − X_j‖ ≤ d_max, as an (L, 2) int64 array sorted by (i, j).
    ‖·‖ is √((Δ₀² + Δ₁²) + Δ₂²) in float64, Δ = X_i − X_j: a pair at exactly d_max so computed is a
    link, and a position that is not finite is within d_max of none. Few points: every pair; more:
    a uniform grid (O(N log N + links)); a k-d tree only where the grid would overflow its int64
    keys, or in neither 2D nor 3D."""
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    n = len(positions)
    d_max = float(d_max)
    if n < 2 or not d_max >= 0:  # a negative or NaN d_max: no distance is within it
        return np.zeros((0, 2), dtype=np.int64)
    if positions.shape[1] in (2, 3) and n <= BRUTE_FORCE_MAX:
        return _brute_links(positions, d_max)
    finite = np.isfinite(positions).all(axis=1)
    if not finite.all():
        kept = np.flatnonzero(finite)
        return kept[links(positions[kept], d_max)].reshape(-1, 2)
    grid = _grid_keys(positions, d_max) if positions.shape[1] in (2, 3) and d_max > 0 else None
    if grid is None:
        return _tree_links(positions, d_max)
    keys, cells = grid
    codes = _grid_links(positions, d_max, keys, np.argsort(keys), cells)  # numpy's sorts: 5× numba's
    codes.sort()
    return _pairs(codes, n)


def adjacency(robots: int, pairs: np.ndarray):
    from scipy.sparse import coo_matrix

    ones = np.ones(len(pairs))
    a = coo_matrix((ones, (pairs[:, 0], pairs[:, 1])), shape=(robots, robots))
    return (a + a.T).tocsr()


def components(robots: int, pairs: np.ndarray) -> tuple[int, np.ndarray]:
    """Number of connected components of the link graph and each robot's component label."""
    from scipy.sparse.csgraph import connected_components

    if robots == 0:
        return 0, np.zeros(0, dtype=np.int64)
    count, labels = connected_components(adjacency(robots, pairs), directed=False)
    return int(count), labels


@compiled
def _root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]  # path halving
        i = parent[i]
    return i


@compiled
def _joining(robots, pairs):
    """Per pair, in order, whether it joins two pieces of the union-find so far (path halving), and
    whether every pair names robots in 0..robots − 1 (the pairs after the first that does not are
    not looked at)."""
    parent = np.arange(robots)
    joins = np.zeros(pairs.shape[0], dtype=np.bool_)
    for p in range(pairs.shape[0]):
        if not (0 <= pairs[p, 0] < robots and 0 <= pairs[p, 1] < robots):
            return joins, False
        a, b = _root(parent, pairs[p, 0]), _root(parent, pairs[p, 1])
        if a != b:
            parent[max(a, b)] = min(a, b)
            joins[p] = True
    return joins, True


@compiled
def _component_count(robots, pairs):
    joins, valid = _joining(robots, pairs)
    return robots - joins.sum() if valid else -1


def _pairs_of(robots: int, pairs: np.ndarray) -> tuple[int, np.ndarray]:
    return int(robots), np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)


def component_count(robots: int, pairs: np.ndarray) -> int:
    """`components(robots, pairs)[0]` without a sparse matrix: union-find over the links, with
    path halving (micro.json's `geometry` times it against scipy's)."""
    count = int(_component_count(*_pairs_of(robots, pairs)))
    if count < 0:
        raise ValueError(f"links name robots outside 0..{robots - 1}")
    return count


def forest(robots: int, pairs: np.ndarray) -> np.ndarray:
    """Per pair, in the given order, whether it joins two pieces of the graph of the pairs before
    it: over pairs sorted by weight, the edges of a minimum spanning forest (Kruskal's rule)."""
    joins, valid = _joining(*_pairs_of(robots, pairs))
    if not valid:
        raise ValueError(f"links name robots outside 0..{robots - 1}")
    return joins


def lambda2(robots: int, pairs: np.ndarray) -> float:
    """Algebraic connectivity: the second-smallest eigenvalue of the link graph's Laplacian
    (0 exactly when the group is disconnected). Small groups: one dense eigendecomposition;
    larger ones: sparse shift-invert Lanczos near 0, about O(N^1.2) on these planar-like graphs."""
    if robots < 2:
        return 0.0
    if component_count(robots, pairs) > 1:
        return 0.0
    from scipy.sparse.csgraph import laplacian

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


@compiled
def _broken(robots, before, after):
    """One merge of the two sorted lists, comparing pair codes i·robots + j."""
    lost = np.empty((before.shape[0], 2), dtype=np.int64)
    count, j, m = 0, 0, after.shape[0]
    later = after[0, 0] * robots + after[0, 1] if m else 0
    for p in range(before.shape[0]):
        code = before[p, 0] * robots + before[p, 1]
        while j < m and later < code:
            j += 1
            if j < m:
                later = after[j, 0] * robots + after[j, 1]
        if j == m or later != code:
            lost[count, 0], lost[count, 1] = before[p, 0], before[p, 1]
            count += 1
    return lost[:count].copy()


def broken(robots: int, before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Links present in `before` and missing in `after`, as an (B, 2) array; both sorted by (i, j),
    as links() gives them."""
    return _broken(
        int(robots),
        np.ascontiguousarray(before, dtype=np.int64).reshape(-1, 2),
        np.ascontiguousarray(after, dtype=np.int64).reshape(-1, 2),
    )


def is_connected(positions: np.ndarray, d_max: float) -> bool:
    return component_count(len(positions), links(positions, d_max)) <= 1


@compiled
def _few_graph(positions, d_max, previous):
    pairs = _brute_links(positions, d_max)
    robots = positions.shape[0]
    return pairs, _broken(robots, previous, pairs), _component_count(robots, pairs)


NO_PAIRS = np.zeros((0, 2), dtype=np.int64)


def graph(positions: np.ndarray, d_max: float, previous: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, int]:
    """`links(positions, d_max)`, the links of `previous` (None: none) it lost (`broken`) and its
    `component_count`, in one compiled call for the few points whose links are every pair's test."""
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    robots, d_max = len(positions), float(d_max)
    before = NO_PAIRS if previous is None else np.ascontiguousarray(previous, dtype=np.int64).reshape(-1, 2)
    if 2 <= robots <= BRUTE_FORCE_MAX and positions.shape[1] in (2, 3) and d_max >= 0:
        pairs, lost, count = _few_graph(positions, d_max, before)
        return pairs, lost, int(count)
    pairs = links(positions, d_max)
    return pairs, broken(robots, before, pairs), component_count(robots, pairs)
