"""The in-process tick fused (`tether.sim`'s floor): sensing, every robot's law and the step in
two compiled calls, with no Python per robot, bit for bit the composed path's
(`model.observation`, `law.steer`, `model.transition`). What stays outside them is per tick, not
per robot, and stays numpy's because the trajectory is numpy's: the seeded PCG64 draws of the
sensing noise (`tether.rng`), and the angles' arctan2 and arccos (numpy's SIMD loops differ from
libm's in the last bit of ~7 % of values, so compiled ones would change the trajectory).

It covers the scalar bound modes (`strict`, `corner`, `corner-all`) with the gradient cost in
2D, the paper's own law; `eligible` says so, and `tether.sim` takes the composed path otherwise."""

from __future__ import annotations

import numpy as np

from tether import rng as streams
from tether.compiled import compiled
from tether.law.bounds import CORNER, CORNER_ALL, SCALAR
from tether.law.corner import _apex_2d, threshold
from tether.law.decide import _decide
from tether.law.rows import _ordered
from tether.model.sensing import _sense, errors, to_body
from tether.model.world import Setup, WorldState
from tether.params import Params


def eligible(params: Params, dim: int) -> bool:
    """Whether the fused tick computes this law: a scalar bound, the gradient cost, 2D."""
    return dim == 2 and params.cost == "gradient" and params.bound in SCALAR


@compiled
def _steer_and_step(
    offsets, ranges, bearings, goals, leaders, frames, positions, corner_apex, want, d0, gain, speed, d_m, margin,
    mode, v_max,
):  # fmt: skip
    """`law.steer` in a scalar mode with the gradient cost (2D), then `model.transition`'s
    positions: x + R·v, summed as numpy's einsum sums it in 2D (r₀v₀ + r₁v₁). Returns the new
    positions and the number of corner robots (eq. 9; 0 unless the mode or `want` needs them)."""
    r, b, units, _ = _ordered(offsets, ranges, bearings)
    robots = len(offsets) - 1
    corners = np.zeros(robots, dtype=np.bool_)
    if want or mode in (CORNER, CORNER_ALL):
        apex = _apex_2d(offsets, b)
        for s in range(robots):
            corners[s] = offsets[s + 1] > offsets[s] and apex[s] < corner_apex
    steps, _, _ = _decide(offsets, r, units, goals, leaders, corners, d0, gain, speed, d_m, margin, mode, v_max)
    moved = np.empty_like(positions)
    for p in range(robots):
        for i in range(2):
            moved[p, i] = positions[p, i] + (frames[p, i, 0] * steps[p, 0] + frames[p, i, 1] * steps[p, 1])
    return moved, corners.sum()


def tick(world: Setup, state: WorldState, pairs: np.ndarray, corners: bool = False) -> tuple[np.ndarray, int]:
    """One tick from `state` (whose links are `pairs`, as `geometry.links` gives them): the
    positions after every robot's step, and the number of corner robots (with `corners`, or in a
    corner mode). The same floats as `transition(world, state, steer(params, observation(world,
    state, pairs).readings).steps).positions`."""
    params, positions = world.params, np.ascontiguousarray(state.positions, dtype=np.float64)
    pairs = np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)
    robots, dim = positions.shape
    goals, leaders = np.zeros((robots, dim)), np.zeros(robots, dtype=bool)
    if world.leader is not None and state.heading is not None:
        goals[world.leader] = to_body(world.frames[world.leader][None], state.heading[None])[0]
        leaders[world.leader] = True
    draw = streams.sensing(world.seed, state.tick)
    count = 2 * len(pairs)
    range_errors = errors(draw, params.range_error, count, world.noise)
    angle_errors = errors(draw, params.angle_error, (count, dim - 1), world.noise)
    frames = np.ascontiguousarray(world.frames, dtype=np.float64)
    sensed = _sense(positions, frames, pairs, range_errors, angle_errors, draw.random(count))
    if sensed is None:
        raise ValueError(f"links name robots outside 0..{robots - 1}")
    offsets, values, bearings = sensed
    bearings[:, 0] += np.arctan2(values[2], values[1])
    v_max = np.inf if params.v_max is None else float(params.v_max)
    moved, count = _steer_and_step(
        offsets, values[0], bearings, goals, leaders, frames, positions, threshold(params), corners,
        params.d0, params.gain, params.leader_speed, params.d_m, params.margin, SCALAR[params.bound], v_max,
    )  # fmt: skip
    return moved, int(count)
