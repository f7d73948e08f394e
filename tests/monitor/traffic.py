"""Bus traffic for the monitor's unit tests, built with the real world model, steering and wire
encoders (no zenoh): what the monitor would receive, in the order it would receive it."""

import numpy as np
from agents.steering import steer
from world.model import initial, observation, setup, transition

from tether.wire import AgentStats, Command, RunInfo, State, Status, keys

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
):
    """(key, payload) of a whole run: per tick the state, every reading, every command. Robots in
    `scale` command their step times that factor; robots in `silent` send no command (held)."""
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
        sensed = observation(world, state)
        steps = np.zeros((n, scenario.dim))
        for robot in range(n):
            reading = sensed.reading(robot, state.tick, world.leader)
            yield keys.reading(run, rids[robot]), reading.encode()
            if robot in silent:
                continue
            steps[robot] = steer(world.params, reading).step * (scale or {}).get(robot, 1.0)
            yield keys.command(run, rids[robot]), Command(state.tick, steps[robot], agent).encode()
        held = np.array(sorted(silent), dtype=np.int64)
        held_steps += len(held)
        state = transition(world, state, steps)
    yield keys.status(run), Status("done", state.tick, ticks, n, held_steps, {}, "", 1.0).encode()
    yield keys.agent_stats(run, agent), AgentStats(agent, rids, n * ticks, n * ticks, {}).encode()
