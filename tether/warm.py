"""Load (or compile, the first time) every compiled kernel a process will call, before it joins a
run: the law in each bound mode, the sensing and the geometry, and the wire's codecs, in 2D and
3D, and `tether sim`'s fused tick. Compiled code is cached on disk (numba's `cache=True`): `make`
and the Docker image run `python -m tether.warm` once, so a process only loads the kernels (well
under a second) instead of compiling them (seconds) on its first tick, which would miss the tick's
deadline."""

from __future__ import annotations

import shutil
from enum import StrEnum

import numpy as np

from tether import compiled, fused, law
from tether.params import BOUND_MODES, Params
from tether.readings import Readings
from tether.wire import decode_commands, decode_readings, encode_command, encode_commands, encode_readings


def _sample(dim: int) -> Readings:
    rng = np.random.default_rng(0)
    parts = [
        Readings.one(rng.uniform(1.0, 9.0, size=count), rng.uniform(0.0, 3.0, size=(count, dim - 1)), dim=dim)
        for count in (0, 1, 3, 6)
    ]
    parts.append(Readings.one([4.0], np.zeros((1, dim - 1)), goal=np.eye(dim)[0], dim=dim))
    return Readings.concat(parts, dim)


class Role(StrEnum):
    """The roles a process can warm for: each loads the kernels it calls, not the others'."""

    WORLD = "world"
    AGENT = "agent"
    MONITOR = "monitor"


DIMS = (2, 3)
PAPER = {2: "paper", 3: "paper-3d"}
"""The scenario whose first tick warms a world, by dimension."""


def warm(role: Role | None = None, dims: tuple[int, ...] = DIMS) -> None:
    """Load (or compile) the kernels `role` calls, in each of `dims`: an agent's law in every bound
    mode and its messages; a monitor's the same, with the audit and the connectivity check; a
    world's sensing, step and messages. None (`python -m tether.warm`): every kernel, `tether
    sim`'s fused tick too. Drop the caches of other versions of the kernels (`tether.compiled`).
    A process warms its run's dimension only, and leaves scipy's linear algebra to the runs that
    call it: the 3D corner's LAPACK (scipy.linalg) and the sparse λ2 of more than 128 robots
    (scipy.sparse.linalg), about 0.3 s of CPU each to import, load when they first run."""
    for old in compiled.stale():
        shutil.rmtree(old, ignore_errors=True)
    unknown = sorted(set(dims) - set(DIMS))
    if unknown:
        raise ValueError(f"no kernels for dimension {unknown[0]}: 2 or 3")
    steers, audits = role in (None, Role.AGENT, Role.MONITOR), role in (None, Role.MONITOR)
    for dim in dims:
        readings = _sample(dim)
        for bound in BOUND_MODES if steers else ():
            params = Params(bound=bound)
            steps = law.steer(params, readings, corners=True).steps
            if audits:
                law.admissible(params, readings, steps)
        back = decode_readings(encode_readings(1, readings), dim).readings
        steps = law.steer(Params(), back).steps if steers else np.zeros((len(back), dim))
        decode_commands([encode_command(1, step, "warm") for step in steps], dim)
        decode_commands(encode_commands([1] * len(steps), steps, "warm"), dim)
    if audits:
        from tether.connectivity import check

        rng = np.random.default_rng(0)
        for dim in dims:  # the grid search (more than 128 robots), a tick's broken links, a small λ2
            points = rng.uniform(0.0, 60.0, size=(300, dim))
            before = check(0, points, 13.0, None, with_lambda2=False)
            check(1, points + rng.normal(0.0, 1.0, size=points.shape), 13.0, before.pairs, with_lambda2=False)
            check(0, points[:32] / 5.0, 13.0, None, with_lambda2=True)
    if role in (None, Role.WORLD):
        _world(dims, fused_too=role is None)


def _world(dims: tuple[int, ...], fused_too: bool) -> None:
    """A tick of the paper's scenario in each of `dims`: sensing and the step (and `tether sim`'s
    fused tick, with the connectivity check it starts from)."""
    from tether.connectivity import check
    from tether.model import initial, observation, setup, transition
    from tether.scenario import resolve

    for dim in dims:
        scenario = resolve(PAPER[dim])
        world = setup(scenario)
        state = initial(scenario, world)
        sensed = observation(world, state).readings
        transition(world, state, np.zeros((len(state.positions), scenario.dim)))
        if fused_too:
            transition(world, state, law.steer(scenario.params, sensed).steps)
            if fused.eligible(scenario.params, scenario.dim):  # `tether sim`'s tick
                c = check(0, state.positions, scenario.params.d_max, None)
                fused.tick(world, state, c.pairs, corners=True)


if __name__ == "__main__":
    warm()
