"""The in-process tick fused (`tether.sim`'s floor): sensing, every robot's law and the step in
two compiled calls, with no Python per robot, bit for bit the composed path's
(`model.observation`, `law.steer`, `model.transition`). What stays outside them is per tick, not
per robot: the angles' arctan2, which stays numpy's because the trajectory is numpy's (numpy's SIMD
loops may differ from libm's in the last bit). The sensing noise is drawn in the first call, by
`tether.rng`'s port of numpy's PCG64 and of its Generator's uniform and random draws, the same
doubles bit for bit (numpy's own Generator for the `extreme` noise, whose draws are integers).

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
from tether.model.sensing import _sense, _to_body, errors
from tether.model.world import Setup, WorldState
from tether.params import Params


def eligible(params: Params, dim: int) -> bool:
    """Whether the fused tick computes this law: a scalar bound, the gradient cost, 2D."""
    return dim == 2 and params.cost == "gradient" and params.bound in SCALAR


@compiled
def _sensed(positions, frames, pairs, entropy, range_error, angle_error, perfect):
    """`model.observe`'s draws and `_sense` (2D) in one call: the tick's stream (`rng.pcg64`) draws
    a range error U[−Δr, Δr] per row and an angle error U[−Δθ, Δθ] per row, as `errors` draws them
    (`perfect`: drawn, then zero). The shuffle's draws (the stream's last) are not drawn, nor the
    rows shuffled: the law takes each reading's rows in its canonical order (`law.rows`), which
    the shuffle does not change (rows of equal range and bearings are equal rows) while every
    value is finite; a position that is not finite keeps the shuffle."""
    pcg = streams.pcg64(entropy)
    count = 2 * pairs.shape[0]
    range_errors, angle_errors = np.empty(count), np.empty((count, 1))
    low = -range_error
    streams.doubles(pcg, range_errors, low, range_error - low)
    low = -angle_error
    streams.doubles(pcg, angle_errors, low, angle_error - low)
    if perfect:
        range_errors[:] = 0.0
        angle_errors[:] = 0.0
    shuffle = not np.isfinite(positions).all()
    draws = np.empty(count if shuffle else 0)
    streams.doubles(pcg, draws, 0.0, 1.0)
    return _sense(positions, frames, pairs, range_errors, angle_errors, draws, shuffle)


@compiled
def _steer_and_step(
    offsets, ranges, bearings, leader, heading, frames, positions, corner_apex, want, d0, gain, speed, d_m, margin,
    mode, v_max,
):  # fmt: skip
    """`law.steer` in a scalar mode with the gradient cost (2D), the leader's (`leader` ≥ 0) goal
    its `heading` in its body frame (`to_body`), then `model.transition`'s positions: x + R·v,
    summed as numpy's einsum sums it in 2D (r₀v₀ + r₁v₁). Returns the new positions and the number
    of corner robots (eq. 9; 0 unless the mode or `want` needs them)."""
    r, b, units, _ = _ordered(offsets, ranges, bearings)
    robots = len(offsets) - 1
    goals, leaders = np.zeros((robots, 2)), np.zeros(robots, dtype=np.bool_)
    if leader >= 0:
        goals[leader] = _to_body(frames[leader : leader + 1], heading.reshape(1, 2))[0]
        leaders[leader] = True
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


COMPILED_NOISE = {"uniform": False, "none": True}
"""The noise kinds whose draws `_sensed` makes (whether they are then zero)."""


def tick(world: Setup, state: WorldState, pairs: np.ndarray, corners: bool = False) -> tuple[np.ndarray, int]:
    """One tick from `state` (whose links are `pairs`, as `geometry.links` gives them): the
    positions after every robot's step, and the number of corner robots (with `corners`, or in a
    corner mode). The same floats as `transition(world, state, steer(params, observation(world,
    state, pairs).readings).steps).positions`."""
    params, positions = world.params, np.ascontiguousarray(state.positions, dtype=np.float64)
    pairs = np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)
    frames = np.ascontiguousarray(world.frames, dtype=np.float64)
    seed, tick = world.seed, state.tick
    if world.noise in COMPILED_NOISE and type(seed) is int and seed >= 0 and tick >= 0:
        entropy = streams.entropy(seed, (streams.SENSING, tick))
        sensed = _sensed(
            positions, frames, pairs, entropy, params.range_error, params.angle_error, COMPILED_NOISE[world.noise]
        )
    else:  # numpy's Generator draws them (`extreme`'s choice)
        draw, count = streams.sensing(seed, tick), 2 * len(pairs)
        range_errors = errors(draw, params.range_error, count, world.noise)
        angle_errors = errors(draw, params.angle_error, (count, 1), world.noise)
        sensed = _sense(positions, frames, pairs, range_errors, angle_errors, draw.random(count))
    if sensed is None:
        raise ValueError(f"links name robots outside 0..{len(positions) - 1}")
    offsets, values, bearings = sensed
    bearings[:, 0] += np.arctan2(values[2], values[1])
    leader = -1 if world.leader is None or state.heading is None else world.leader
    heading = np.zeros(2) if leader < 0 else np.ascontiguousarray(state.heading, dtype=np.float64)
    v_max = np.inf if params.v_max is None else float(params.v_max)
    moved, count = _steer_and_step(
        offsets, values[0], bearings, leader, heading, frames, positions, threshold(params), corners,
        params.d0, params.gain, params.leader_speed, params.d_m, params.margin, SCALAR[params.bound], v_max,
    )  # fmt: skip
    return moved, int(count)
