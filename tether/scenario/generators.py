"""Deterministic initial groups: a connected random scatter with a target link count, and the
triangular lattice at spacing d_m of the paper's deadlock example (Fig. 3)."""

from __future__ import annotations

import math

import numpy as np

from tether import geometry
from tether import rng as streams
from tether.errors import ScenarioError

TOLERANCE = 3  # accept a scatter whose link count is within this of the target
ATTEMPTS = 8  # fresh samples tried before settling for the closest one
REFINES = 24  # size corrections per sample after long spanning-tree edges are contracted
REACH = 0.9  # a contracted edge ends REACH·d_max long
NEIGHBOURS = 12  # the nearest neighbours of each point among which its spanning-tree edges are sought
FEW = geometry.BRUTE_FORCE_MAX  # up to this many points a scatter is drawn from every pair, with no scipy


def lattice(rows: int, cols: int, spacing: float, layers: int | None = None) -> np.ndarray:
    """Triangular lattice (rows offset by spacing/2), every neighbour pair `spacing` apart; with
    `layers`, a 3D close packing (ABAB stacking) of such layers, nearest neighbours still `spacing` apart."""
    j, i = np.divmod(np.arange(rows * cols), cols)
    x = (i + 0.5 * (j % 2)) * spacing
    y = j * (spacing * math.sqrt(3) / 2)
    plane = np.stack([x, y], axis=1)
    if layers is None:
        return plane
    stacked = []
    for k in range(layers):
        shift = (k % 2) * np.array([spacing / 2, spacing * math.sqrt(3) / 6])
        z = np.full((len(plane), 1), k * spacing * math.sqrt(2 / 3))
        stacked.append(np.hstack([plane + shift, z]))
    return np.vstack(stacked)


def spanning_tree(points: np.ndarray) -> np.ndarray:
    """Parent of each point in a (near-)minimum Euclidean spanning tree rooted at point 0 (root: itself),
    from the MST of the k-nearest-neighbour graph (Delaunay edges if that graph is not connected).
    Up to FEW points, the neighbours and the tree come from every pair, with no scipy: the same
    tree while the distances are distinct, and scipy's imports (0.4–0.5 s of CPU) out of a
    process's start-up."""
    robots, dim = points.shape
    k = min(robots - 1, NEIGHBOURS)
    if robots <= FEW:
        gaps = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
        np.fill_diagonal(gaps, np.inf)
        near = np.argsort(gaps, axis=1, kind="stable")[:, :k]
    else:
        from scipy.spatial import cKDTree  # scipy only where a large scatter is drawn

        near = cKDTree(points).query(points, k + 1)[1][:, 1:]
    pairs = np.stack([np.repeat(np.arange(robots), k), near.ravel()], axis=1)
    if geometry.component_count(robots, pairs) > 1:
        from scipy.spatial import Delaunay

        simplices = Delaunay(points).simplices
        pairs = np.vstack([simplices[:, [a, b]] for a in range(dim + 1) for b in range(a + 1, dim + 1)])
    pairs = np.unique(np.sort(pairs, axis=1), axis=0)  # coo_matrix would sum duplicate edges
    weight = np.maximum(np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1), 1e-300)
    parent = _tree_few(robots, pairs, weight) if robots <= FEW else _tree(robots, pairs, weight)
    if (parent < 0).any():  # pragma: no cover - Delaunay edges always span
        raise ScenarioError("generator", "could not build a spanning tree of the scatter")
    return parent


def _tree(robots: int, pairs: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """The parents, towards point 0, in the minimum spanning tree of the weighted pairs (scipy's)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

    graph = minimum_spanning_tree(coo_matrix((weight, (pairs[:, 0], pairs[:, 1])), shape=(robots, robots)))
    _, parent = breadth_first_order(graph, 0, directed=False, return_predecessors=True)
    parent[0] = 0
    return parent


def _tree_few(robots: int, pairs: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """`_tree` for a few points, with no scipy: Kruskal's tree (`geometry.forest` over the pairs,
    lightest first), then the parents towards point 0 (-1: not reached)."""
    ordered = pairs[np.argsort(weight, kind="stable")]
    near: list[list[int]] = [[] for _ in range(robots)]
    for i, j in ordered[geometry.forest(robots, ordered)].tolist():
        near[i].append(j)
        near[j].append(i)
    parent = np.full(robots, -1, dtype=np.int64)
    parent[0], queue = 0, [0]
    for node in queue:
        for other in near[node]:
            if parent[other] < 0:
                parent[other] = node
                queue.append(other)
    return parent


def contract(points: np.ndarray, parent: np.ndarray, radius: float) -> np.ndarray:
    """Shorten every spanning-tree edge longer than `radius` to REACH·radius by translating the
    child's whole subtree (its internal distances stay): the result is connected at `radius`."""
    edge = points - points[parent]
    length = np.linalg.norm(edge, axis=1)
    shift = np.where(
        (length > radius)[:, None], -edge * (1 - REACH * radius / np.maximum(length, 1e-300))[:, None], 0.0
    )
    up = parent.copy()
    while (up != 0).any():  # pointer jumping: each shift becomes the sum over its ancestors
        shift = shift + shift[up]
        up = up[up]
    return points + shift


def scatter(robots: int, links: int, dim: int, d_max: float, seed: int, box=None, center=None) -> np.ndarray:
    """A connected scatter: uniform in a box (sides in proportion `box`, centred on `center`) sized
    so that the link count (pairs within d_max) is as close to `links` as practical, with any
    cut-off pieces pulled in along a spanning tree."""
    maximum = robots * (robots - 1) // 2
    if not robots - 1 <= links <= maximum:
        raise ScenarioError(
            "generator.links",
            f"a connected group of {robots} robots has between {robots - 1} and {maximum} links, got {links}",
        )
    shape = np.ones(dim) if box is None else np.asarray(box, dtype=float) / max(box)
    center = np.zeros(dim) if center is None else np.asarray(center, dtype=float)
    if robots == 1:
        return center[None].copy()
    best: tuple[np.ndarray, int] | None = None
    for attempt in range(ATTEMPTS):
        unit = streams.stream(seed, streams.GENERATOR, attempt).random((robots, dim)) * shape - shape / 2
        positions, error = _fit(unit, links, d_max, center)
        if best is None or abs(error) < abs(best[1]):
            best = positions, error
        if abs(error) <= TOLERANCE:
            break
    assert best is not None  # ATTEMPTS > 0
    return best[0]


def _fit(unit: np.ndarray, links: int, d_max: float, center: np.ndarray) -> tuple[np.ndarray, int]:
    """Pick k, scale the points so exactly k pairs lie within d_max, contract the spanning tree to
    connect them, and search k (secant steps kept inside a bracket) until the link count is `links`."""
    distances = _pair_distances(unit, min(len(unit) * (len(unit) - 1) // 2, 2 * links + 16))
    parent = spanning_tree(unit)
    low, high = 1, len(distances)
    best: tuple[np.ndarray, int] | None = None
    k, tried = links, set()
    for _ in range(REFINES):
        k = int(np.clip(k, low, high))
        if k in tried:
            k = (low + high) // 2
            if k in tried:
                break
        tried.add(k)
        radius = distances[k - 1] * (1 + 1e-6) if k == len(distances) else (distances[k - 1] + distances[k]) / 2
        positions = contract(unit, parent, radius) * (d_max / radius) + center
        error = len(geometry.links(positions, d_max)) - links
        if best is None or abs(error) < abs(best[1]):
            best = positions, error
        if error == 0:
            break
        if error > 0:
            high = k - 1
        else:
            low = k + 1
        if low > high:
            break
        k -= error
    assert best is not None  # REFINES > 0
    return best


def _pair_distances(unit: np.ndarray, wanted: int) -> np.ndarray:
    """The `wanted` smallest pairwise distances (sorted), found with a growing k-d tree radius."""
    robots, dim = unit.shape
    if robots <= FEW:  # every pair's distance, as the tree's pairs below give it
        i, j = np.triu_indices(robots, 1)
        return np.sort(np.linalg.norm(unit[i] - unit[j], axis=1))[:wanted]
    volume = float(np.prod(np.ptp(unit, axis=0))) or 1.0
    ball = math.pi if dim == 2 else 4 * math.pi / 3
    radius = (wanted * volume / (robots * (robots - 1) / 2 * ball)) ** (1 / dim)
    from scipy.spatial import cKDTree

    tree = cKDTree(unit)
    while True:
        pairs = tree.query_pairs(radius, output_type="ndarray")
        if len(pairs) >= wanted or len(pairs) == robots * (robots - 1) // 2:
            break
        radius *= 1.5
    gaps = np.linalg.norm(unit[pairs[:, 0]] - unit[pairs[:, 1]], axis=1)
    return np.sort(gaps)[:wanted]
