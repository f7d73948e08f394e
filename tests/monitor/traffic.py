"""Bus traffic for the monitor's unit tests, built with the real world model, law and wire
encoders (no zenoh): what the monitor would receive, in the order it would receive it."""

import numpy as np

from tether import law
from tether.model import initial, observation, setup, transition
from tether.wire import AgentStats, RunInfo, State, Status, encode_batch, encode_command, encode_readings, keys

RUN = "unit"


def info_of(scenario, ticks: int, run: str = RUN) -> RunInfo:
    return RunInfo(
        run, scenario.robots, scenario.dim, ticks, scenario.seed, scenario.params.to_dict(), scenario.to_dict()
    )


def traffic(
    scenario,
    ticks: int,
    run: str = RUN,
    scale: dict[int, float] | None = None,
    agent: str = "a1",
    silent: frozenset = frozenset(),
    interleave: bool = True,
    batched: bool = False,
):
    """(key, payload) of a whole run: per tick the state, every reading and every command (each
    robot's command right after its reading if `interleave`, else after all the readings). Robots
    in `scale` command their step times that factor; robots in `silent` send no command (held).
    `batched`: the commands of a tick in one agent's `commands` message, after the readings."""
    world = setup(scenario)
    state = initial(scenario, world)
    n = scenario.robots
    rids = [keys.rid(i, n) for i in range(n)]
    held = np.zeros(0, dtype=np.int64)
    held_steps = 0
    yield keys.status(run), Status("running", 0, ticks, n).encode()
    while True:
        yield keys.state(run), State(state.tick, state.positions, world.leader, held, held_steps, 0).encode()
        if state.tick >= ticks:
            break
        readings = observation(world, state).readings
        steps = law.steer(world.params, readings).steps
        for robot, factor in (scale or {}).items():
            steps[robot] = steps[robot] * factor
        steps[sorted(silent)] = 0.0
        payloads = encode_readings(state.tick, readings)
        commands = {
            robot: (keys.command(run, rids[robot]), encode_command(state.tick, steps[robot], agent))
            for robot in range(n)
            if robot not in silent
        }
        if batched:
            yield from ((keys.reading(run, rids[robot]), payloads[robot]) for robot in range(n))
            robots = np.array(sorted(commands), dtype=np.int64)
            yield keys.agent_commands(run, agent), encode_batch(state.tick, robots, steps[robots], agent)
        for robot in range(n if not batched else 0):
            yield keys.reading(run, rids[robot]), payloads[robot]
            if interleave and robot in commands:
                yield commands[robot]
        if not interleave and not batched:
            yield from commands.values()
        held = np.array(sorted(silent), dtype=np.int64)
        held_steps += len(held)
        state = transition(world, state, steps)
    yield keys.status(run), Status("done", state.tick, ticks, n, held_steps, {}, "", 1.0).encode()
    yield keys.agent_stats(run, agent), AgentStats(agent, rids, n * ticks, n * ticks, {}).encode()
