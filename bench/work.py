"""The work: tether's own computing for each tick, in one process with no bus. The world senses,
encodes the readings, decodes and judges the commands and steps. Each agent's controllers decode
and steer, and encode the commands. The monitor's handler checks, audits, mirrors and writes a
real MCAP log. These are the same calls the processes make, timed per role with the process's CPU
clock.

tether's tick is the ceiling's exchange plus this work, so the work bounds tether ÷ ceiling from
above, whatever the bus costs:
- by time: every tick, the world senses and encodes, then waits for the slowest agent to decode
  and steer its whole batch before its first command goes out, then steps (`critical`; judging
  the commands and encoding them can overlap the exchange, so they are left out of it);
- by CPU: the cores must carry the ceiling's CPU per tick plus all of the work.

    python -m bench.work --robots N --agents K --ticks T [--every E]   (prints one JSON line)"""

from __future__ import annotations

import argparse
import json
import logging
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import tether.blas  # noqa: F401  (first: OpenBLAS on one thread, as in every tether process)
from bench import scenario_args
from tether.agents.controller import Controller
from tether.launch import blocks
from tether.model import initial, observation, setup, transition
from tether.monitor.live.handler import Monitor, Recording
from tether.monitor.log.recorder import Recorder
from tether.monitor.log.scene import Scene
from tether.options import indices
from tether.scenario import resolve
from tether.warm import warm
from tether.wire import RunInfo, State, encode_readings, keys
from tether.world.referee import Claims, Collector

RUN = "work"


def scenario_of(robots: int):
    name = scenario_args(robots)[0]
    return resolve(name) if name == "paper" else resolve(name, robots=robots)


class Clock:
    """CPU seconds per role."""

    def __init__(self, roles):
        self.seconds = {role: 0.0 for role in roles}
        self.role, self.since = None, 0.0

    def to(self, role: str | None) -> None:
        now = time.process_time()
        if self.role is not None:
            self.seconds[self.role] += now - self.since
        self.role, self.since = role, now


def run(robots: int, agents: int, ticks: int, every: int = 1, out: Path | None = None) -> dict:
    """`ticks` ticks of the work; CPU ms per tick of each role, the sum and the critical path."""
    warm()  # the compiled kernels, as every process loads them before it joins a run
    scenario = scenario_of(robots)
    world, n, dim = setup(scenario), scenario.robots, scenario.dim
    state = initial(scenario, world)
    rids = [keys.rid(i, n) for i in range(n)]
    names = [f"a{k}" for k in range(agents)]
    teams = []
    claims = Claims(RUN, n)
    for name, spec in zip(names, blocks(n, agents)):
        team = Controller(scenario.params, name, dim)
        for i in indices(spec):
            team.add(rids[i])
            claims.update(keys.claim(RUN, rids[i], name), True)
        teams.append(team)
    routes = {keys.command(RUN, rid): i for i, rid in enumerate(rids)}
    reading_keys = [keys.reading(RUN, rid) for rid in rids]
    info = RunInfo(RUN, n, dim, ticks, world.seed, scenario.params.to_dict(), scenario.to_dict())
    clock = Clock(["world", "judging", "monitor", *names, *(f"{name}-encoding" for name in names)])
    with tempfile.TemporaryDirectory() as tmp:
        path = out or Path(tmp) / "work.mcap"
        monitor = Monitor(info, Recording(every=every))
        recorder = Recorder(path, Scene(scenario.params.d_max, rids))
        held, held_steps, rejected = np.zeros(0, dtype=np.int64), 0, 0
        for _ in range(ticks):
            clock.to("world")
            payloads = encode_readings(state.tick, observation(world, state).readings)
            state_payload = State(
                state.tick, state.positions, -1 if world.leader is None else world.leader, held, held_steps
            ).encode()
            commands = []
            for name, team in zip(names, teams):
                clock.to(name)
                mine = [(rid, p) for rid, p in zip(rids, payloads) if rid in team]
                results = team.handle(mine)
                clock.to(f"{name}-encoding")
                commands += [(keys.command(RUN, rid), c) for (rid, _), c in zip(mine, results) if isinstance(c, bytes)]
            clock.to("judging")
            collector = Collector(RUN, state.tick, dim, claims, routes)
            rejected += len(collector.offer(commands))
            held = collector.held()
            held_steps += len(held)
            clock.to("world")
            state = transition(world, state, collector.steps)
            clock.to("monitor")
            recorder.write(
                monitor.on_samples([(keys.state(RUN), state_payload), *zip(reading_keys, payloads), *commands])
            )
        recorder.write(monitor.close())
        recorder.close()
        clock.to(None)
        size = path.stat().st_size
    per_tick = {role: round(1e3 * s / ticks, 4) for role, s in clock.seconds.items()}
    steering = [per_tick[name] for name in names]
    return {
        "robots": n,
        "agents": agents,
        "ticks": ticks,
        "every": every,
        "cpu_ms_per_tick": per_tick,
        "world_ms_per_tick": round(per_tick["world"] + per_tick["judging"], 4),
        "agents_ms_per_tick": round(sum(steering) + sum(per_tick[f"{name}-encoding"] for name in names), 4),
        "work_ms_per_tick": round(sum(per_tick.values()), 4),
        "critical_ms_per_tick": round(per_tick["world"] + max(steering), 4),
        "audited": monitor.audit.audited,
        "violations": monitor.audit.violations,
        "held_steps": held_steps,
        "rejected": rejected,
        "mcap_bytes_per_tick": round(size / ticks),
    }


def bounds(work: dict, ceiling: dict, cores: int | None = None) -> dict:
    """The most tether ÷ ceiling the work allows: by time, the ceiling's tick plus the critical
    path; by CPU, the ceiling's CPU per tick plus all the work on `cores` cores."""
    cores = cores or os.cpu_count() or 1
    rate, tick = ceiling["ticks_per_second"], 1e3 / ceiling["ticks_per_second"]
    by_time = tick / (tick + work["critical_ms_per_tick"])
    by_cpu = 1e3 * cores / (ceiling["cpu_ms_per_tick"] + work["work_ms_per_tick"]) / rate
    return {"by_time": round(by_time, 3), "by_cpu": round(by_cpu, 3), "bound": round(min(by_time, by_cpu, 1.0), 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", type=int, default=32)
    parser.add_argument("--agents", type=int, default=2)
    parser.add_argument("--ticks", type=int, default=100)
    parser.add_argument("--every", type=int, default=1, help="mirror and /scene on every n-th tick")
    args = parser.parse_args()
    logging.getLogger("tether").setLevel(logging.ERROR)  # link breaks are the monitor's to log, not this bench's
    print(json.dumps(run(args.robots, args.agents, args.ticks, args.every)))


if __name__ == "__main__":
    main()
