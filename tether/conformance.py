"""Reusable conformance checks (in the style of PettingZoo's seed_test): plain functions that take
the function under test and raise AssertionError with a clear message when a contract of the
paper's strategy is broken. A steering function has the shape of `tether.law.steer`:
`steer(params, readings) -> Decisions` (only its `steps` are checked)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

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


# ---------------------------------------------------------------- any law (tether check-law)

LAW_TOLERANCE = 1e-9
"""How far a law's step may move, relative to max(1, |step|), when its reading is reordered,
rotated or mirrored."""


@dataclass(frozen=True)
class Property:
    """One conformance property of a law: its `name`, whether it holds, and when it does not a
    counterexample (a reading and the steps that disagree)."""

    name: str
    ok: bool
    counterexample: str = ""

    def line(self) -> str:
        return f"{'ok  ' if self.ok else 'FAIL'}  {self.name}" + ("" if self.ok else f": {self.counterexample}")


def sample_readings(dim: int, params: Params, rng: np.random.Generator, batch: int = 24) -> Readings:
    """A batch of valid readings of `dim`: readings with no neighbour and with one come first (a
    follower and a leader each), then some with up to 8 neighbours within d_m, a leader among them."""
    counts = [0, 0, 1, 1] + rng.integers(2, 9, size=max(batch - 4, 0)).tolist()
    total = int(sum(counts))
    ranges = rng.uniform(0.2 * params.d_max, params.d_m, size=total)
    if dim == 2:
        bearings = rng.uniform(-math.pi, math.pi, size=(total, 1))
    else:
        bearings = np.column_stack([rng.uniform(-math.pi, math.pi, total), np.arccos(rng.uniform(-1, 1, total))])
    leaders = np.zeros(len(counts), dtype=bool)
    leaders[[1, 3, len(counts) - 1]] = True
    goals = np.zeros((len(counts), dim))
    raw = rng.normal(size=(int(leaders.sum()), dim))
    goals[leaders] = raw / np.linalg.norm(raw, axis=1)[:, None]
    return Readings(dim, np.concatenate([[0], np.cumsum(counts)]), ranges, bearings, goals, leaders)


def _bearings_of(units: np.ndarray) -> np.ndarray:
    if units.shape[1] == 2:
        return np.arctan2(units[:, 1], units[:, 0])[:, None]
    return np.column_stack([np.arctan2(units[:, 1], units[:, 0]), np.arccos(np.clip(units[:, 2], -1.0, 1.0))])


def transformed(readings: Readings, matrix: np.ndarray) -> Readings:
    """The readings as a robot whose body frame is turned by the orthogonal `matrix` (a rotation
    or a mirror) senses them: every bearing and goal mapped by it."""
    from tether.law.rows import unit_directions

    units = unit_directions(readings.bearings) @ matrix.T
    return Readings(
        readings.dim,
        readings.offsets,
        readings.ranges,
        _bearings_of(units),
        readings.goals @ matrix.T,
        readings.leaders,
    )


def rotation(dim: int, rng: np.random.Generator) -> np.ndarray:
    """A random rotation of the plane or of space (determinant +1)."""
    if dim == 2:
        a = rng.uniform(-math.pi, math.pi)
        return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def mirror(dim: int) -> np.ndarray:
    """The reflection y -> -y."""
    m = np.eye(dim)
    m[1, 1] = -1.0
    return m


def _describe(readings: Readings, b: int) -> str:
    lo, hi = int(readings.offsets[b]), int(readings.offsets[b + 1])
    kind = f"leader, goal {np.round(readings.goals[b], 6).tolist()}" if readings.leaders[b] else "follower"
    rows = [
        [round(float(r), 6), *np.round(t, 6).tolist()] for r, t in zip(readings.ranges[lo:hi], readings.bearings[lo:hi])
    ]
    return f"{readings.dim}D {kind}, {hi - lo} neighbours [range, bearings] {rows}"


def _far(got: np.ndarray, expected: np.ndarray) -> np.ndarray:
    scale = np.maximum(1.0, np.linalg.norm(expected, axis=1))
    return np.abs(got - expected).max(axis=1, initial=0.0) > LAW_TOLERANCE * scale


def law_properties(chosen, params: Params, dims=(2, 3), seed: int = 0, batch: int = 24) -> list[Property]:
    """The conformance properties of a law (`tether.law.laws.Chosen`) with sensing `params`, on
    random valid readings of each of `dims` (readings with none and one neighbour among them):
    finite steps of the right shape, deterministic, independent of the order of a reading's
    rows and of the batch's (each step from its own reading alone), no global frame (rotating
    every bearing rotates the step, 2D and 3D; mirror images), no step above a declared speed
    cap. Each property holds or carries a counterexample."""

    rng = np.random.default_rng(seed)
    found: dict[str, str] = {}
    names = ["finite steps of the right shape", "deterministic", "rows of a reading in any order"]
    names += ["each step from its own reading alone", "no global frame: rotations", "no global frame: mirror images"]
    cap = chosen.cap(params)
    if cap is not None:
        names.append(f"no step above the speed cap {cap:g}")

    def call(readings: Readings) -> np.ndarray | str:
        try:
            out = np.asarray(chosen.steps(params, readings), dtype=float)
        except Exception as exc:
            return f"raised {type(exc).__name__}: {exc}"
        return out

    def fail(name: str, text: str) -> None:
        found.setdefault(name, text)

    for dim in dims:
        readings = sample_readings(dim, params, rng, batch)
        steps = call(readings)
        if isinstance(steps, str):
            fail(names[0], f"{dim}D, {len(readings)} readings: {steps}")
            continue
        if steps.shape != (len(readings), dim):
            fail(names[0], f"{dim}D: steps of shape {steps.shape} for {len(readings)} readings")
            continue
        bad = np.flatnonzero(~np.isfinite(steps).all(axis=1))
        if len(bad):
            fail(names[0], f"{_describe(readings, int(bad[0]))} -> step {steps[bad[0]].tolist()}")
            continue
        for extreme in (readings.reading(0), Readings.concat([], dim)):
            got = call(extreme)
            if isinstance(got, str) or got.shape != (len(extreme), dim) or not np.isfinite(got).all():
                what = "a batch of no reading" if not len(extreme) else _describe(extreme, 0)
                fail(names[0], f"{what} -> {got if isinstance(got, str) else got.tolist()}")
        again = call(readings)
        if isinstance(again, str) or again.tobytes() != steps.tobytes():
            fail(names[1], f"{dim}D: two calls on the same {len(readings)} readings differ")
        order = np.lexsort((rng.random(len(readings.ranges)), readings.owners))
        shuffled = Readings(
            dim, readings.offsets, readings.ranges[order], readings.bearings[order], readings.goals, readings.leaders
        )
        got = call(shuffled)
        if not isinstance(got, str):
            wrong = np.flatnonzero(_far(got, steps))
            if len(wrong):
                b = int(wrong[0])
                fail(names[2], f"{_describe(readings, b)}: step {steps[b].tolist()}, reordered {got[b].tolist()}")
        perm = rng.permutation(len(readings))
        got = call(readings.take(perm))
        if not isinstance(got, str):
            wrong = np.flatnonzero(_far(got, steps[perm]))
            if len(wrong):
                b = int(perm[wrong[0]])
                fail(
                    names[3],
                    f"{_describe(readings, b)}: step {steps[b].tolist()}, {got[wrong[0]].tolist()} in another batch",
                )
        for name, matrices in ((names[4], [rotation(dim, rng) for _ in range(3)]), (names[5], [mirror(dim)])):
            for m in matrices:
                got = call(transformed(readings, m))
                if isinstance(got, str):
                    fail(name, got)
                    break
                wrong = np.flatnonzero(_far(got, steps @ m.T))
                if len(wrong):
                    b = int(wrong[0])
                    fail(
                        name,
                        f"{_describe(readings, b)}: step {steps[b].tolist()}; with the frame turned by "
                        f"{np.round(m, 4).tolist()}, {got[b].tolist()} instead of {(m @ steps[b]).tolist()}",
                    )
                    break
        if cap is not None:
            lengths = np.linalg.norm(steps, axis=1)
            over = np.flatnonzero(lengths > cap + STEP_SLACK)
            if len(over):
                fail(names[6], f"{_describe(readings, int(over[0]))}: |step| {lengths[over[0]]!r}")
    return [Property(name, name not in found, found.get(name, "")) for name in names]


def check_law(law, params: Params | None = None, dims=(2, 3), seed: int = 0) -> None:
    """Raise AssertionError naming every property `law` fails (a name, a `Law`, a function or a
    `Chosen`; `tether.conformance.law_properties`): for a user's own tests, e.g.
    `check_law("mypkg.flock:steer")`."""
    from tether import laws

    if isinstance(law, str):
        law = laws.choose(law)
    elif isinstance(law, laws.Law) or (callable(law) and not isinstance(law, laws.Chosen)):
        law = laws.Chosen(law if isinstance(law, laws.Law) else laws.Law(law), getattr(law, "__name__", "law"), "")
    failed = [p for p in law_properties(law, params or Params(), dims, seed) if not p.ok]
    if failed:
        raise AssertionError(
            f"law {law.name!r} fails {len(failed)} properties:\n" + "\n".join(p.line() for p in failed)
        )
