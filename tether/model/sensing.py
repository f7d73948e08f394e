"""The measurement model (paper §II, Fig. 1): every robot within d_max is sensed with range
error U[−Δr, Δr] and each angle error U[−Δθ, Δθ], drawn afresh per ordered pair per tick,
in the sensing robot's own body frame, in shuffled order, with no identities."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tether import geometry
from tether.compiled import compiled
from tether.params import Params
from tether.readings import Readings


def body_frames(robots: int, dim: int, kind: str, rng: np.random.Generator) -> np.ndarray:
    """(N, dim, dim) rotations whose columns are each robot's body axes in the world frame."""
    if kind == "aligned":
        return np.broadcast_to(np.eye(dim), (robots, dim, dim)).copy()
    if dim == 2:
        angle = rng.uniform(-np.pi, np.pi, robots)
        c, s = np.cos(angle), np.sin(angle)
        return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], 1)
    from scipy.spatial.transform import Rotation  # 3D only: scipy stays out of a 2D process

    return Rotation.random(robots, random_state=rng).as_matrix()


@compiled
def _to_body(frames, vectors):
    out = np.empty(vectors.shape)
    for p in range(vectors.shape[0]):
        for k in range(vectors.shape[1]):
            value = frames[p, 0, k] * vectors[p, 0]
            for i in range(1, vectors.shape[1]):
                value += frames[p, i, k] * vectors[p, i]
            out[p, k] = value
    return out


def to_body(frames: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """World-frame vectors (P, dim) into the body frames (P, dim, dim): Rᵀ w, summed row by row
    (the same float64 as einsum's "pij,pi->pj", and as the sensing kernel's)."""
    return _to_body(np.ascontiguousarray(frames, dtype=np.float64), np.ascontiguousarray(vectors, dtype=np.float64))


def to_world(frames: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Body-frame vectors (P, dim) into the world frame: R v."""
    return np.einsum("pij,pj->pi", frames, vectors)


@dataclass(frozen=True, eq=False)
class Observation:
    """All readings of one tick, robot i's as reading i, and the links they were sensed over."""

    readings: Readings
    pairs: np.ndarray


def errors(rng: np.random.Generator, bound: float, shape, noise: str) -> np.ndarray:
    """Realised sensing errors. `uniform`: U[−bound, bound] (the paper's model); `extreme`: ±bound
    with equal odds (the worst case the proofs must survive); `none`: a perfect sensor, while the
    robots still assume the bounds Δr and Δθ. Each draws the same amount from `rng`."""
    if noise == "none":
        rng.random(shape)
        return np.zeros(shape)
    if noise == "extreme":
        return bound * rng.choice(np.array([-1.0, 1.0]), size=shape)
    return rng.uniform(-bound, bound, shape)


@compiled
def _increasing(values, lo, hi):
    increasing = True
    for a in range(lo + 1, hi):
        increasing &= values[a - 1] <= values[a]
    return increasing


@compiled
def _sense(positions, frames, pairs, range_errors, angle_errors, draws, shuffle=True):
    """All of observe's arithmetic but the angles' arccos and atan2, which stay numpy's (its SIMD
    results and libm's, numba's, differ in the last bit). Row r of the links' directed pairs
    (src, dst) sorted by (src, dst) takes range_errors[r], angle_errors[r] and draws[r]; each
    robot's rows are then sorted by src + draw in float64: numpy's argsort(src + draws, "stable")
    exactly (by draw; equal sums in row order). Returns each robot's first row and, in that order,
    (dim + 1, rows) values: the range max(0, ‖v‖ + e_r) of v = R_srcᵀ(x_dst − x_src), v₀, v₁ and in
    3D the zenith's cosine clip(v₂ / max(‖v‖, 1e-300), −1, 1) (to_body's, law.rows.norms's and
    numpy's float64 operations, in their order); and the angle errors. None if a pair names a
    robot out of range. Without `shuffle`, each robot's rows stay in dst order (`draws` unread)."""
    robots, dim = positions.shape
    links, rows = pairs.shape[0], 2 * pairs.shape[0]
    offsets = np.zeros(robots + 1, dtype=np.int64)
    for p in range(links):
        for side in range(2):
            i = pairs[p, side]
            if i < 0 or i >= robots:
                return None
            offsets[i + 1] += 1
    for i in range(robots):
        offsets[i + 1] += offsets[i]
    dst, fill = np.empty(rows, dtype=np.int64), offsets[:-1].copy()
    for p in range(links):  # a link (i, j): row i→j and row j→i
        i, j = pairs[p, 0], pairs[p, 1]
        dst[fill[i]] = j
        fill[i] += 1
        dst[fill[j]] = i
        fill[j] += 1
    keys, order = np.empty(rows), np.arange(rows)
    for i in range(robots):
        lo, hi = offsets[i], offsets[i + 1]
        if not _increasing(dst, lo, hi):  # sorted already when the pairs are, as links() gives them
            dst[lo:hi] = np.sort(dst[lo:hi])
        if not shuffle:
            continue
        for row in range(lo, hi):
            keys[row] = float(i) + draws[row]
        if hi - lo > 32:
            order[lo:hi] = lo + np.argsort(keys[lo:hi], kind="mergesort")  # stable
            continue
        for a in range(lo, hi):  # a row's place: the rows before it (branch-free, 2× an insertion sort)
            key, place = keys[a], lo
            for b in range(lo, a):
                place += keys[b] <= key
            for b in range(a + 1, hi):
                place += keys[b] < key
            order[place] = a
    values, angles = np.empty((dim + 1, rows)), np.empty((rows, dim - 1))  # one array: fewer to box
    for i in range(robots):
        for a in range(offsets[i], offsets[i + 1]):
            row = order[a]
            j = dst[row]
            d0, d1 = positions[j, 0] - positions[i, 0], positions[j, 1] - positions[i, 1]
            if dim == 2:  # unrolled: loops over the axes here cost 2× the kernel
                v0 = frames[i, 0, 0] * d0 + frames[i, 1, 0] * d1
                v1 = frames[i, 0, 1] * d0 + frames[i, 1, 1] * d1
                norm = math.sqrt(v0 * v0 + v1 * v1)
                angles[a, 0] = angle_errors[row, 0]
            else:
                d2 = positions[j, 2] - positions[i, 2]
                v0 = (frames[i, 0, 0] * d0 + frames[i, 1, 0] * d1) + frames[i, 2, 0] * d2
                v1 = (frames[i, 0, 1] * d0 + frames[i, 1, 1] * d1) + frames[i, 2, 1] * d2
                v2 = (frames[i, 0, 2] * d0 + frames[i, 1, 2] * d1) + frames[i, 2, 2] * d2
                norm = math.sqrt((v0 * v0 + v1 * v1) + v2 * v2)
                c = v2 / (1e-300 if norm < 1e-300 else norm)  # np.maximum's, NaN kept
                values[3, a] = -1.0 if c < -1.0 else 1.0 if c > 1.0 else c  # np.clip's, NaN kept
                angles[a, 0], angles[a, 1] = angle_errors[row, 0], angle_errors[row, 1]
            value = norm + range_errors[row]
            values[0, a] = 0.0 if value < 0.0 else value  # np.maximum(0.0, ·), NaN kept
            values[1, a], values[2, a] = v0, v1
    return offsets, values, angles


def observe(
    positions: np.ndarray,
    frames: np.ndarray,
    params: Params,
    rng: np.random.Generator,
    pairs: np.ndarray | None = None,
    noise: str = "uniform",
    goals: np.ndarray | None = None,
    leaders: np.ndarray | None = None,
) -> Observation:
    """Readings of every robot from the true positions (`pairs`: the links, if already known,
    in any order); `goals` (N, dim) where `leaders` (N,) are set. Rows are the links' directed
    pairs sorted by (src, dst); `rng` draws, in this order, a range error per row, the angle errors
    per row (side by side in 3D), and a uniform [0, 1) per row, by which each robot's rows are
    shuffled (sorted by src + draw, stably). Angles: 2D atan2(v₁, v₀); 3D azimuth atan2(v₁, v₀)
    and zenith arccos(v₂ / ‖v‖), v the body-frame relative position."""
    robots, dim = positions.shape
    if dim not in (2, 3):
        raise ValueError(f"sensing is 2D or 3D, not {dim}D")
    if pairs is None:
        pairs = geometry.links(positions, params.d_max)
    count = 2 * len(pairs)
    range_errors = errors(rng, params.range_error, count, noise)
    angle_errors = errors(rng, params.angle_error, (count, dim - 1), noise)
    sensed = _sense(
        np.ascontiguousarray(positions, dtype=np.float64),
        np.ascontiguousarray(frames, dtype=np.float64),
        np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2),
        range_errors,
        angle_errors,
        rng.random(count),
    )
    if sensed is None:
        raise ValueError(f"links name robots outside 0..{robots - 1}")
    offsets, values, bearings = sensed  # the angle errors, to which the angles are added
    bearings[:, 0] += np.arctan2(values[2], values[1])
    if dim == 3:
        bearings[:, 1] += np.arccos(values[3])
    goals = np.zeros((robots, dim)) if goals is None else np.asarray(goals, dtype=np.float64)
    leaders = np.zeros(robots, dtype=bool) if leaders is None else np.asarray(leaders, dtype=bool)
    # (finite positions give finite rows: nothing here to check again)
    return Observation(Readings.checked(dim, offsets, values[0], bearings, goals, leaders), pairs)
