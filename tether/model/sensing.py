"""The measurement model (paper §II, Fig. 1): every robot within d_max is sensed with range
error U[−Δr, Δr] and each angle error U[−Δθ, Δθ], drawn afresh per ordered pair per tick,
in the sensing robot's own body frame, in shuffled order, with no identities."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tether import geometry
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
    return Rotation.random(robots, random_state=rng).as_matrix()


def to_body(frames: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """World-frame vectors (P, dim) into the body frames (P, dim, dim): Rᵀ w, summed row by row
    (the same float64 as einsum's "pij,pi->pj", with less overhead on a tick's readings)."""
    out = frames[:, 0, :] * vectors[:, 0:1]
    for i in range(1, vectors.shape[1]):
        out += frames[:, i, :] * vectors[:, i : i + 1]
    return out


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
    """Readings of every robot from the true positions (`pairs`: the links, if already known);
    `goals` (N, dim) where `leaders` (N,) are set."""
    robots, dim = positions.shape
    if pairs is None:
        pairs = geometry.links(positions, params.d_max)
    src = np.concatenate([pairs[:, 0], pairs[:, 1]])
    dst = np.concatenate([pairs[:, 1], pairs[:, 0]])
    canonical = np.argsort(src * robots + dst, kind="stable")  # by (src, dst): the codes are unique
    src, dst = src[canonical], dst[canonical]
    rel = to_body(frames.take(src, axis=0), positions.take(dst, axis=0) - positions.take(src, axis=0))
    true_range = rel[:, 0] * rel[:, 0]  # np.linalg.norm's own sum, in its order, without its overhead
    for i in range(1, dim):
        true_range += rel[:, i] * rel[:, i]
    true_range = np.sqrt(true_range)
    ranges = np.maximum(0.0, true_range + errors(rng, params.range_error, len(src), noise))
    if dim == 2:
        angles = np.arctan2(rel[:, 1], rel[:, 0])[:, None]
    else:
        zenith = np.arccos(np.clip(rel[:, 2] / np.maximum(true_range, 1e-300), -1.0, 1.0))
        angles = np.stack([np.arctan2(rel[:, 1], rel[:, 0]), zenith], axis=1)
    angles = angles + errors(rng, params.angle_error, angles.shape, noise)
    shuffled = np.argsort(src + rng.random(len(src)), kind="stable")  # each robot's rows in random
    #   order: lexsort((draws, src))'s, as src is sorted and each draw is in [0, 1) (a sum rounded up
    #   to src + 1 ties, and stays in its robot's rows: the sort is stable)
    offsets = np.zeros(robots + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=robots), out=offsets[1:])
    goals = np.zeros((robots, dim)) if goals is None else goals
    leaders = np.zeros(robots, dtype=bool) if leaders is None else leaders
    return Observation(Readings(dim, offsets, ranges[shuffled], angles[shuffled], goals, leaders), pairs)
