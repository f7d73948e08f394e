"""Microbenchmarks behind the design choices of docs/performance.md. Writes
bench/results/micro.json. Not a test: timings are noisy, compare within one run.

- declarations: seconds to declare n publishers in one zenoh session (it grows faster than n);
- waiting: CPU share of a loop waiting on 4 idle subscribers, sleep-polling (bus.Idle) against
  sleeping in a bus.Pump;
- lambda2: ms per λ2 of the `large` scenario, dense eigendecomposition against geometry.lambda2;
- geometry: ms for the links of `large` and for counting their components, union-find
  (geometry.component_count) against scipy (geometry.components); µs for a tick's sensing;
- openblas: CPU ms per dense eigendecomposition at 256 robots, OpenBLAS on 1 thread against 2;
- monitor: µs per robot-tick of the monitor's handler (decode, audit, check, per-tick records) over
  3 ticks of `large` at 1,024 robots, in process, and of writing its entries to the log;
- agent_batch: µs for one agent's batch of 16 `paper` robots at tick 0 (decode, steer, encode).

    python -m bench.micro"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.sparse.csgraph import laplacian

import tether.blas  # noqa: F401  (first: OpenBLAS on one thread, as in every tether process)
from tether import bus, geometry, law
from tether.agents.controller import Controller
from tether.model import initial, observation, setup, transition
from tether.monitor.live.handler import Monitor
from tether.monitor.log.recorder import Recorder
from tether.monitor.log.scene import Scene
from tether.scenario import resolve
from tether.wire import RunInfo, State, encode_command, encode_readings, keys

RESULTS = Path(__file__).resolve().parent / "results"


def session():
    return bus.open_session(bus.config("peer", ["tcp/127.0.0.1:0"]))


def declarations(sizes=(1000, 2000, 4000)) -> dict:
    out = {}
    for n in sizes:
        with session() as s:
            started = time.perf_counter()
            pubs = [bus.publisher(s, f"micro/{n}/r{i:05d}/reading") for i in range(n)]
            out[n] = round(time.perf_counter() - started, 3)
            del pubs
    return out


def waiting(seconds: float = 3.0) -> dict:
    with session() as s:
        subs = [bus.subscriber(s, f"micro/wait/{i}") for i in range(4)]
        idle, started, cpu = bus.Idle(), time.perf_counter(), time.process_time()
        while time.perf_counter() - started < seconds:
            if not [x for sub in subs for x in bus.drain(sub)]:
                idle.wait()
        polling = (time.process_time() - cpu) / seconds
        pump = bus.Pump(subs[0])
        started, cpu = time.perf_counter(), time.process_time()
        while time.perf_counter() - started < seconds:
            pump.take(timeout=5e-3)
        sleeping = (time.process_time() - cpu) / seconds
        pump.close()
    return {"polling_cpu_share": round(polling, 4), "pump_cpu_share": round(sleeping, 4)}


def lambda2(sizes=(256, 1024, 10000), dense_up_to: int = 1024) -> dict:
    out = {}
    for n in sizes:
        scenario = resolve("large", robots=n)
        pairs = geometry.links(np.asarray(scenario.positions, float), scenario.params.d_max)
        row = {}
        started = time.perf_counter()
        geometry.lambda2(n, pairs)
        row["library_ms"] = round(1e3 * (time.perf_counter() - started), 2)
        if n <= dense_up_to:
            lap = laplacian(geometry.adjacency(n, pairs)).toarray()
            started = time.perf_counter()
            np.linalg.eigvalsh(lap)
            row["dense_ms"] = round(1e3 * (time.perf_counter() - started), 2)
        out[n] = row
    return out


def traffic(scenario, ticks: int, run: str = "micro") -> list[tuple[str, bytes]]:
    """The bus samples (key, payload) of `ticks` ticks: state, readings and commands of the real law."""
    world, n = setup(scenario), scenario.robots
    state, rids = initial(scenario, world), [keys.rid(i, n) for i in range(n)]
    leader = -1 if world.leader is None else world.leader
    out = []
    for _ in range(ticks):
        out.append((keys.state(run), State(state.tick, state.positions, leader).encode()))
        readings = observation(world, state).readings
        steps = law.steer(world.params, readings).steps
        out += zip((keys.reading(run, rid) for rid in rids), encode_readings(state.tick, readings))
        out += [(keys.command(run, rid), encode_command(state.tick, step, "a1")) for rid, step in zip(rids, steps)]
        state = transition(world, state, steps)
    return out


def best_of(fn, repeats: int) -> float:
    """The shortest of `repeats` timed calls, in seconds."""
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return min(times)


def monitoring(robots: int = 1024, ticks: int = 3, repeats: int = 3) -> dict:
    scenario = resolve("large", robots=robots)
    samples = traffic(scenario, ticks)
    info = RunInfo("micro", robots, scenario.dim, ticks, 0, scenario.params.to_dict(), scenario.to_dict())
    handled = best_of(lambda: Monitor(info).on_samples(samples) + Monitor(info).close(), repeats) / 2
    entries = Monitor(info).on_samples(samples)
    with tempfile.TemporaryDirectory() as tmp:
        monitor = Monitor(info)

        def write():
            recorder = Recorder(Path(tmp) / "m.mcap", Scene(scenario.params.d_max, monitor.rids))
            recorder.write(entries)
            recorder.close()

        written = best_of(write, repeats)
    per = 1e6 / (robots * ticks)
    return {
        "robots": robots,
        "ticks": ticks,
        "handler_us_per_robot_tick": round(handled * per, 2),
        "log_us_per_robot_tick": round(written * per, 2),
    }


def agent_batch(robots: int = 16, repeats: int = 200) -> dict:
    scenario = resolve("paper")
    n = scenario.robots
    readings = [
        (keys.rid(i, n), p) for i, (k, p) in enumerate(s for s in traffic(scenario, 1) if s[0].endswith("/reading"))
    ][:robots]

    def batch():
        controller = Controller(scenario.params, "a1", scenario.dim)
        for rid, _ in readings:
            controller.add(rid)
        controller.handle(readings)

    return {"robots": robots, "us_per_batch": round(1e6 * best_of(batch, repeats), 1)}


def geometric(sizes=(256, 10000), repeats: int = 5) -> dict:
    out = {}
    for n in sizes:
        scenario = resolve("large", robots=n)
        world = setup(scenario)
        positions = initial(scenario, world).positions
        pairs = geometry.links(positions, scenario.params.d_max)
        state = initial(scenario, world)

        def timed(fn, scale: float) -> float:
            return round(scale * best_of(fn, repeats), 2)

        out[n] = {
            "links_ms": timed(lambda x=positions, d=scenario.params.d_max: geometry.links(x, d), 1e3),
            "component_count_ms": timed(lambda n=n, p=pairs: geometry.component_count(n, p), 1e3),
            "scipy_components_ms": timed(lambda n=n, p=pairs: geometry.components(n, p), 1e3),
            "sensing_us": timed(lambda w=world, s=state: observation(w, s), 1e6),
        }
    return out


EIGVALSH = (
    "import os, time, numpy as np; from tether import geometry; from tether.scenario import resolve;"
    "from tether.model import initial, setup; from scipy.sparse.csgraph import laplacian;"
    "s = resolve('large', robots=256); x = initial(s, setup(s)).positions;"
    "lap = laplacian(geometry.adjacency(256, geometry.links(x, s.params.d_max))).toarray();"
    "np.linalg.eigvalsh(lap); c = time.process_time();"
    "[np.linalg.eigvalsh(lap) for _ in range(20)]; print((time.process_time() - c) / 20)"
)


def openblas(threads=(1, 2)) -> dict:
    """CPU per dense λ2 eigendecomposition at 256 robots in a fresh process per thread count (the
    count is fixed when numpy loads)."""
    out = {}
    for n in threads:
        env = {**os.environ, "OPENBLAS_NUM_THREADS": str(n)}
        text = subprocess.run(
            [sys.executable, "-c", EIGVALSH],
            env=env,
            capture_output=True,
            text=True,
            check=True,
            cwd=Path(__file__).resolve().parents[1],
        ).stdout
        out[f"{n}_thread_cpu_ms"] = round(1e3 * float(text.strip()), 2)
    return out


def main() -> None:
    results = {
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "declarations_seconds": declarations(),
        "waiting": waiting(),
        "lambda2": lambda2(),
        "monitor": monitoring(),
        "agent_batch": agent_batch(),
        "geometry": geometric(),
        "openblas": openblas(),
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "micro.json").write_text(json.dumps(results, indent=1) + "\n")
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
