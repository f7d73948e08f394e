"""Reusable conformance checks (in the style of PettingZoo's seed_test): plain functions that take
the function under test and raise AssertionError with a clear message when a contract of the
paper's strategy is broken. A steering function has the shape of `tether.law.steer`:
`steer(params, readings) -> Decisions` (only its `steps` are checked)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from tether import law
from tether.connectivity import check
from tether.model import initial, observation, setup, transition
from tether.params import Params
from tether.readings import Readings

Steer = Callable[[Params, Readings], "law.Decisions"]

STEP_SLACK = 1e-12
"""Absolute slack on |step| ≤ v_max and on the audit's verdict."""

ORDER_TOLERANCE = 1e-9
"""How far a step may move when the neighbours are listed in another order, or rotated (2D)."""

ROTATIONS = (0.7, math.pi / 2, -2.5)
SHUFFLES = 3  # other orders of every reading's rows


def _fail(what: str, readings: Readings, b: int, detail: str) -> None:
    kind = "leader" if readings.leaders[b] else "follower"
    raise AssertionError(
        f"steering contract: {what} (reading {b}, {readings.dim}D, {readings.counts[b]} neighbours, {kind}): {detail}"
    )


def _shuffled(readings: Readings, rng: np.random.Generator) -> Readings:
    """The same readings with each one's rows listed in another order."""
    order = np.lexsort((rng.random(len(readings.ranges)), readings.owners))
    return Readings(
        readings.dim,
        readings.offsets,
        readings.ranges[order],
        readings.bearings[order],
        readings.goals,
        readings.leaders,
    )


def _rotated(readings: Readings, angle: float) -> Readings:
    turned = (readings.bearings + angle + math.pi) % (2 * math.pi) - math.pi
    c, s = math.cos(angle), math.sin(angle)
    goals = readings.goals @ np.array([[c, s], [-s, c]])
    return Readings(2, readings.offsets, readings.ranges, turned, goals, readings.leaders)


def check_steering_contract(steer: Steer, params: Params, readings: Readings, seed: int = 0) -> None:
    """For every reading of the batch, the step of `steer` is finite, of the reading's dim, admissible
    (`tether.law.admissible`: eq. 3, eq. 10 or the `safe` rule; a follower with nothing in range
    must stay still), within v_max, deterministic to the byte, the same alone as in the batch (in any
    order and any split of it), independent of the order of the reading's rows (to
    ORDER_TOLERANCE), and, for cost 'gradient' in 2D away from the corner threshold,
    rotation-equivariant (eq. 14)."""
    steps = np.asarray(steer(params, readings).steps)
    if steps.shape != (len(readings), readings.dim):
        raise AssertionError(f"steering contract: steps of shape {steps.shape} for {len(readings)} readings")
    lengths = np.linalg.norm(steps, axis=1)
    ok = law.admissible(params, readings, steps, STEP_SLACK)
    for b in range(len(readings)):
        if not np.isfinite(steps[b]).all():
            _fail("finite step", readings, b, f"step {steps[b]}")
        if not ok[b]:
            _fail("admissible step", readings, b, f"step {steps[b]!r} (|step| {lengths[b]!r}, mode {params.bound})")
        if params.v_max is not None and lengths[b] > params.v_max + STEP_SLACK:
            _fail("|step| <= v_max", readings, b, f"|step| = {lengths[b]!r} > v_max {params.v_max!r}")
    again = np.asarray(steer(params, readings).steps)
    if again.tobytes() != steps.tobytes():
        raise AssertionError("steering contract: deterministic: two calls on the same readings differ")
    rng = np.random.default_rng(seed)
    for b in range(len(readings)):
        alone = np.asarray(steer(params, readings.reading(b)).steps)[0]
        if alone.tobytes() != steps[b].tobytes():
            _fail("the same alone as in a batch", readings, b, f"alone {alone!r}, in the batch {steps[b]!r}")
    order = rng.permutation(len(readings))
    permuted = np.asarray(steer(params, readings.take(order)).steps)
    if permuted.tobytes() != steps[order].tobytes():
        raise AssertionError("steering contract: permuting the batch must permute the steps")
    if len(readings) > 1:
        cut = int(rng.integers(1, len(readings)))
        halves = np.concatenate(
            [
                np.asarray(steer(params, readings.take(np.arange(cut))).steps),
                np.asarray(steer(params, readings.take(np.arange(cut, len(readings)))).steps),
            ]
        )
        if halves.tobytes() != steps.tobytes():
            raise AssertionError(f"steering contract: splitting the batch at {cut} changed the steps")
    for _ in range(SHUFFLES):
        shuffled = np.asarray(steer(params, _shuffled(readings, rng)).steps)
        for moved in np.flatnonzero(np.abs(shuffled - steps).max(axis=1, initial=0.0) > ORDER_TOLERANCE).tolist():
            _fail("independent of the order of the rows", readings, moved, f"{shuffled[moved]!r}, not {steps[moved]!r}")
    if readings.dim != 2 or params.cost != "gradient":
        return
    corners = law.steer(params, readings, corners=True).corners
    for angle in ROTATIONS:
        turned_readings = _rotated(readings, angle)
        turned = np.asarray(steer(params, turned_readings).steps)
        same = law.steer(params, turned_readings, corners=True).corners == corners
        expected = steps @ np.array([[math.cos(angle), math.sin(angle)], [-math.sin(angle), math.cos(angle)]])
        tolerance = ORDER_TOLERANCE * np.maximum(1.0, lengths)
        for wrong in np.flatnonzero(same & (np.abs(turned - expected).max(axis=1, initial=0.0) > tolerance)).tolist():
            _fail(
                "rotation-equivariant (gradient, 2D)",
                readings,
                wrong,
                f"rotating by {angle} gives {turned[wrong]!r}, expected {expected[wrong]!r}",
            )


def run(
    steer: Steer,
    scenario,
    ticks: int,
    seed: int | None = None,
    noise: str | None = None,
    on_tick: Callable | None = None,
) -> np.ndarray:
    """The world model stepped `ticks` times with `steer` (connectivity checked on every state,
    handed to `on_tick`); the positions of every tick (ticks + 1, N, dim)."""
    world = setup(scenario, seed, noise)
    state = initial(scenario, world)
    trail, previous = [state.positions], None
    for _ in range(ticks + 1):
        c = check(state.tick, state.positions, world.params.d_max, previous, with_lambda2=False)
        previous = c.pairs
        if on_tick is not None:
            on_tick(c)
        if state.tick == ticks:
            break
        state = transition(world, state, np.asarray(steer(world.params, observation(world, state).readings).steps))
        trail.append(state.positions)
    return np.stack(trail)


def check_links_kept(steer: Steer, scenario, ticks: int, seed: int | None = None, noise: str = "extreme") -> None:
    """Theorem 1 / Remark 1: no link present at tick t is missing at t + 1, with `steer` on every
    robot and the sensing errors at their bounds (`noise="extreme"`)."""
    broken_at: list[tuple[int, list]] = []

    def watch(c) -> None:
        if len(c.broken):
            broken_at.append((c.tick, c.broken[:3].tolist()))

    run(steer, scenario, ticks, seed, noise, watch)
    if broken_at:
        tick, pairs = broken_at[0]
        raise AssertionError(
            f"{scenario.name}: links {pairs} broke at tick {tick} "
            f"(bound {scenario.params.bound}, {len(broken_at)} ticks with breaks)"
        )


def check_connected(steer: Steer, scenario, ticks: int, seed: int | None = None, noise: str = "extreme") -> None:
    """Definition 2 on every tick: the group stays connected, with `steer` on every robot."""
    split: list[tuple[int, int]] = []

    def watch(c) -> None:
        if c.components > 1:
            split.append((c.tick, c.components))

    run(steer, scenario, ticks, seed, noise, watch)
    if split:
        raise AssertionError(
            f"{scenario.name}: disconnected at tick {split[0][0]} ({split[0][1]} components, "
            f"{len(split)} ticks disconnected, bound {scenario.params.bound})"
        )


def check_determinism(simulate: Callable, scenario, ticks: int, seed: int | None = None) -> None:
    """`simulate(scenario, ticks, seed)` (positions (ticks + 1, N, dim)) gives identical
    trajectories for a seed, and another one for another seed (when the scenario has noise or
    random body frames)."""
    first, again = simulate(scenario, ticks, seed), simulate(scenario, ticks, seed)
    if not np.array_equal(first, again):
        raise AssertionError(f"{scenario.name}: two runs with seed {seed} differ")
    noisy = scenario.params.range_error > 0 or scenario.params.angle_error_deg > 0
    if noisy and ticks > 0:
        other = simulate(scenario, ticks, (seed if seed is not None else scenario.seed) + 1)
        if np.array_equal(first[1:], other[1:]):
            raise AssertionError(f"{scenario.name}: the seed has no effect on the trajectory")
