"""Reusable conformance checks (in the style of PettingZoo's seed_test): plain functions that raise
AssertionError with a clear message when a contract of the paper's strategy is broken."""

from __future__ import annotations

import math

import numpy as np

from agents.steering import admissible, apex_angle, bound_for, directions, steer
from tether.errors import WireError
from tether.params import Params
from tether.wire.messages import Reading

STEP_SLACK = 1e-12
"""Absolute slack on |step| ≤ bound and |step| ≤ v_max."""

ORDER_TOLERANCE = 1e-9
"""How far the step may move when the neighbours are listed in another order, or rotated (2D)."""

ROTATIONS = (0.7, math.pi / 2, -2.5)


def _fail(what: str, reading: Reading, detail: str) -> None:
    raise AssertionError(f"steering contract: {what} (tick {reading.tick}, {reading.dim}D, "
                         f"{len(reading.ranges)} neighbours, {'leader' if reading.goal is not None else 'follower'}): {detail}")


def _permuted(reading: Reading, order: np.ndarray) -> Reading:
    bearings = np.asarray(reading.bearings, dtype=float).reshape(len(reading.ranges), reading.dim - 1)
    return Reading(reading.tick, reading.dim, np.asarray(reading.ranges, dtype=float)[order], bearings[order], reading.goal)


def _rotated(reading: Reading, angle: float) -> Reading:
    bearings = np.asarray(reading.bearings, dtype=float).reshape(-1, 1)
    turned = (bearings + angle + math.pi) % (2 * math.pi) - math.pi
    goal = None
    if reading.goal is not None:
        goal = _rotation(angle) @ np.asarray(reading.goal, dtype=float)
    return Reading(reading.tick, reading.dim, np.asarray(reading.ranges, dtype=float), turned, goal)


def _rotation(angle: float) -> np.ndarray:
    return np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])


def _orders(count: int) -> list[np.ndarray]:
    if count < 2:
        return []
    index = np.arange(count)
    return [index[::-1], np.roll(index, 1), np.concatenate([index[1::2], index[::2]])]


def check_steering_contract(params: Params, reading: Reading) -> None:
    """The step of `agents.steering.steer` is finite, of the reading's dim, within bound_for (eq. 3 /
    eq. 10) and v_max (mode 'safe': also `admissible`, the per-neighbour ball-or-disk rule, to
    STEP_SLACK), zero for a follower with nothing in range, deterministic to the byte,
    independent of the neighbours' order (to ORDER_TOLERANCE), and, for cost 'gradient' in 2D,
    rotation-equivariant (eq. 14): rotating every bearing (and the goal) rotates the step."""
    decision = steer(params, reading)
    step = np.asarray(decision.step)
    if step.shape != (reading.dim,):
        _fail("step shape", reading, f"got {step.shape}, expected ({reading.dim},)")
    if not np.isfinite(step).all():
        _fail("finite step", reading, f"step {step}")
    length = float(np.linalg.norm(step))
    applied = bound_for(params, reading)
    if applied != decision.bound:
        _fail("bound_for agrees with steer", reading, f"bound_for {applied} but steer used {decision.bound}")
    if length > applied + STEP_SLACK:
        _fail("|step| <= bound", reading, f"|step| = {length!r} > bound {applied!r} (mode {params.bound})")
    if params.bound == "safe" and not admissible(params, reading, step, STEP_SLACK):
        _fail("step admissible (safe: ball or disk for every neighbour)", reading, f"step {step!r}")
    if reading.goal is None and len(reading.ranges) == 0 and length != 0.0:
        _fail("lone follower stays still", reading, f"step {step}")
    if params.v_max is not None and length > params.v_max + STEP_SLACK:
        _fail("|step| <= v_max", reading, f"|step| = {length!r} > v_max {params.v_max!r}")

    again = steer(params, reading)
    if again.step.tobytes() != step.tobytes() or again.bound != decision.bound or again.corner != decision.corner:
        _fail("deterministic", reading, f"first {step!r}, then {again.step!r}")

    for order in _orders(len(reading.ranges)):
        other = steer(params, _permuted(reading, order)).step
        if not np.allclose(other, step, rtol=0.0, atol=ORDER_TOLERANCE):
            _fail("independent of neighbour order", reading, f"order {order.tolist()} gives {other!r}, not {step!r}")

    if reading.dim != 2 or params.cost != "gradient":
        return
    threshold = math.pi - params.angle_error
    for angle in ROTATIONS:
        turned = steer(params, _rotated(reading, angle))
        if turned.corner != decision.corner:
            apex = apex_angle(directions(np.asarray(reading.bearings, dtype=float), 2))
            if abs(apex - threshold) > ORDER_TOLERANCE:
                _fail("rotation keeps the corner test", reading,
                      f"rotating by {angle} turns corner {decision.corner} into {turned.corner} (apex {apex}, threshold {threshold})")
            continue
        expected = _rotation(angle) @ step
        tolerance = ORDER_TOLERANCE * max(1.0, length)
        if not np.allclose(turned.step, expected, rtol=0.0, atol=tolerance):
            _fail("rotation-equivariant (gradient, 2D)", reading,
                  f"rotating by {angle} gives {turned.step!r}, expected {expected!r}")


def check_links_kept(scenario, ticks: int, seed: int | None = None, noise: str = "extreme") -> None:
    """Theorem 1 / Remark 1: under the bound of eq. 3 no link present at tick t is missing at
    t + 1. Runs the world model and every robot's steering in process, errors at their bounds."""
    from tether.sim import simulate

    broken_at = []

    def watch(c) -> None:
        if len(c.broken):
            broken_at.append((c.tick, c.broken[:3].tolist()))

    simulate(scenario, ticks, seed, on_tick=watch, noise=noise)
    if broken_at:
        tick, pairs = broken_at[0]
        raise AssertionError(f"{scenario.name}: links {pairs} broke at tick {tick} "
                             f"(bound {scenario.params.bound}, {len(broken_at)} ticks with breaks)")


def check_determinism(scenario, ticks: int, seed: int | None = None) -> None:
    """Same scenario and seed give identical trajectories; another seed gives another one
    (when the scenario has any noise or random body frames)."""
    from tether.sim import simulate

    first = simulate(scenario, ticks, seed, keep_positions=True).positions
    again = simulate(scenario, ticks, seed, keep_positions=True).positions
    if not np.array_equal(first, again):
        raise AssertionError(f"{scenario.name}: two runs with seed {seed} differ")
    noisy = scenario.params.range_error > 0 or scenario.params.angle_error_deg > 0
    if noisy and ticks > 0:
        other = simulate(scenario, ticks, (seed if seed is not None else scenario.seed) + 1, keep_positions=True)
        if np.array_equal(first[1:], other.positions[1:]):
            raise AssertionError(f"{scenario.name}: the seed has no effect on the trajectory")


def _same_decision(what: str, reading: Reading, got, expected) -> None:
    if isinstance(expected, WireError) or isinstance(got, WireError):
        if not (isinstance(expected, WireError) and isinstance(got, WireError) and got.reason == expected.reason):
            _fail(what, reading, f"got {got!r}, expected {expected!r}")
        return
    if got.step.tobytes() != expected.step.tobytes() or got.desired.tobytes() != expected.desired.tobytes():
        _fail(what, reading, f"step {got.step!r} (desired {got.desired!r}), expected {expected.step!r} "
                             f"(desired {expected.desired!r})")
    if (got.bound, got.corner, got.leader) != (expected.bound, expected.corner, expected.leader):
        _fail(what, reading, f"bound/corner/leader {(got.bound, got.corner, got.leader)}, "
                             f"expected {(expected.bound, expected.corner, expected.leader)}")


def check_batch_equivalence(params: Params, readings: list[Reading], seed: int = 0) -> None:
    """`agents.batch` steers each reading as if it were alone, bit for bit: steer_batch equals
    `steer` on every reading (a malformed one: the same rejection, and only for it); permuting the
    batch permutes the results; splitting it in two (at every cut, or a sample of cuts) gives the
    same results; steps_batch gives the same steps; and steer_rows on the concatenated rows of
    the well-formed readings of each dimension (the in-process simulator's path) gives them too."""
    from agents.batch import steer_batch, steer_rows, steps_batch

    readings = list(readings)
    alone = []
    for reading in readings:
        try:
            alone.append(steer(params, reading))
        except WireError as exc:
            alone.append(exc)
    together = steer_batch(params, readings)
    if len(together) != len(readings):
        raise AssertionError(f"steer_batch gave {len(together)} results for {len(readings)} readings")
    for reading, got, expected in zip(readings, together, alone):
        _same_decision("batch equals steering alone", reading, got, expected)

    for reading, step, expected in zip(readings, steps_batch(params, readings), alone):
        if isinstance(expected, WireError):
            if not (isinstance(step, WireError) and step.reason == expected.reason):
                _fail("steps_batch rejects what steer rejects", reading, f"got {step!r}, expected {expected!r}")
        elif isinstance(step, WireError) or step.tobytes() != expected.step.tobytes():
            _fail("steps_batch equals steering alone", reading, f"got {step!r}, expected {expected.step!r}")

    rng = np.random.default_rng(seed)
    for order in (_orders(len(readings)) + [rng.permutation(len(readings))] if len(readings) > 1 else []):
        for i, got in zip(order, steer_batch(params, [readings[i] for i in order])):
            _same_decision(f"permuting the batch ({order.tolist()}) permutes the results", readings[i], got, alone[i])

    cuts = range(1, len(readings))
    if len(cuts) > 4:
        cuts = sorted({1, len(readings) - 1, *rng.choice(np.arange(1, len(readings)), 2, replace=False).tolist()})
    for cut in cuts:
        halves = steer_batch(params, readings[:cut]) + steer_batch(params, readings[cut:])
        for reading, got, expected in zip(readings, halves, alone):
            _same_decision(f"splitting the batch at {cut}", reading, got, expected)

    for dim in (2, 3):
        chosen = [i for i, (r, e) in enumerate(zip(readings, alone)) if r.dim == dim and not isinstance(e, WireError)]
        if not chosen:
            continue
        group = [readings[i] for i in chosen]
        leaders = np.array([r.goal is not None for r in group])
        goals = np.array([np.asarray(r.goal, dtype=float) if r.goal is not None else np.zeros(dim) for r in group])
        rows = steer_rows(params, dim, [len(r.ranges) for r in group],
                          np.concatenate([np.asarray(r.ranges, dtype=float) for r in group]),
                          np.concatenate([np.asarray(r.bearings, dtype=float).reshape(-1, dim - 1) for r in group]),
                          goals, leaders)
        for j, i in enumerate(chosen):
            expected = alone[i]
            if (rows.steps[j].tobytes() != expected.step.tobytes() or rows.bounds[j] != expected.bound
                    or bool(rows.corners[j]) != expected.corner):
                _fail("steer_rows equals steering alone", readings[i],
                      f"step {rows.steps[j]!r} bound {rows.bounds[j]!r}, expected {expected.step!r} bound {expected.bound!r}")
