"""Microbenchmarks behind the design choices of docs/performance.md. Writes
bench/results/micro.json. Not a test: timings are noisy, compare within one run.

- declarations: seconds to declare n publishers in one zenoh session (it grows faster than n);
- waiting: CPU share of a loop waiting on 4 idle subscribers, sleep-polling (bus.Idle) against
  sleeping in a bus.Pump;
- lambda2: ms per λ2 of the `large` scenario, dense eigendecomposition against geometry.lambda2;
- geometry: ms for the links of `large` and for counting their components, union-find
  (geometry.component_count) against scipy (geometry.components); µs for a tick's sensing;
- openblas: CPU ms per dense eigendecomposition at 256 robots, OpenBLAS on 1 thread against 2;
- zstd: ms to compress the mirror messages of the paper's first 90 ticks (under a 1 MB chunk), at
  the log's level against the library's default;
- mirror: µs per reading mirrored, as JSON by json.dumps of a dict against protobuf by
  mirror.reading_proto (the log's);
- audit: µs per robot-tick of the auditor's work (decode, audit, mirror: monitor.robots) over one
  batch of 3 ticks of `large` at 1,024 robots, in process;
- agent_batch: µs for one agent's batch of 16 `paper` robots at tick 0 (decode, steer, encode).

    python -m bench.micro"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import zstandard
from monitor.recorder import ZSTD_LEVEL
from monitor.robots import COMMAND, READING, RobotTraffic
from monitor.schemas import dumps
from scipy.sparse.csgraph import laplacian
from world.model import initial, observation, setup, transition

import tether.blas  # noqa: F401 (first: OpenBLAS on one thread, as in every tether process)
from agents.controller import Controllers
from monitor import mirror
from tether import bus, geometry
from tether.scenario import resolve
from tether.wire import Command, Reading, keys
from tether.wire.batch import encode_readings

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


def mirrored(neighbours: int = 27, repeats: int = 5000) -> dict:
    rng = np.random.default_rng(0)
    reading = Reading(100, 2, rng.uniform(0, 13, neighbours), rng.uniform(-3, 3, (neighbours, 1)))

    def as_dict():
        return dumps(
            {
                "tick": reading.tick,
                "dim": reading.dim,
                "ranges": reading.ranges.tolist(),
                "bearings": reading.bearings.ravel().tolist(),
                "goal": [],
            }
        )

    out = {}
    for name, fn in (("json_dumps_us", as_dict), ("protobuf_us", lambda: mirror.reading_proto(reading))):
        started = time.perf_counter()
        for _ in range(repeats):
            fn()
        out[name] = round(1e6 * (time.perf_counter() - started) / repeats, 2)
    out["neighbours"] = neighbours
    return out


def traffic(scenario, ticks: int) -> tuple[list[str], list[tuple]]:
    """The robot ids and the auditor's items (kind, robot, key, payload, ns) of `ticks` ticks,
    steered by the real controllers."""
    world, n = setup(scenario), scenario.robots
    state, rids = initial(scenario, world), [keys.rid(i, n) for i in range(n)]
    controllers = Controllers(scenario.params, "a1", scenario.dim)
    for rid in rids:
        controllers.add(rid)
    items = []
    for _ in range(ticks):
        sensed = observation(world, state)
        o = sensed.observation
        payloads = encode_readings(state.tick, scenario.dim, o.offsets, o.ranges, o.bearings, sensed.goal, world.leader)
        commands = controllers.handle_many(list(zip(rids, payloads)))
        for i, (payload, (_, command)) in enumerate(zip(payloads, commands)):
            items += [
                (READING, i, keys.reading("micro", rids[i]), payload, 0),
                (COMMAND, i, keys.command("micro", rids[i]), command.encode(), 0),
            ]
        state = transition(world, state, np.array([command.step for _, command in commands]))
    return rids, items


def best_of(fn, repeats: int) -> float:
    """The shortest of `repeats` timed calls, in seconds."""
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return min(times)


def audit(robots: int = 1024, ticks: int = 3, repeats: int = 5) -> dict:
    scenario = resolve("large", robots=robots)
    rids, items = traffic(scenario, ticks)
    params = scenario.params.to_dict()
    seconds = best_of(lambda: RobotTraffic(params, rids, scenario.dim, 1).handle(items), repeats)
    return {"robots": robots, "ticks": ticks, "us_per_robot_tick": round(1e6 * seconds / (robots * ticks), 2)}


def agent_batch(robots: int = 16, repeats: int = 200) -> dict:
    scenario = resolve("paper")
    rids, items = traffic(scenario, 1)
    readings = [(rids[robot], payload) for kind, robot, _, payload, _ in items if kind == READING][:robots]

    def batch():
        controllers = Controllers(scenario.params, "a1", scenario.dim)
        for rid, _ in readings:
            controllers.add(rid)
        [command.encode() for _, command in controllers.handle_many(readings)]

    return {"robots": robots, "us_per_batch": round(1e6 * best_of(batch, repeats), 1)}


def geometric(sizes=(256, 10000), repeats: int = 5) -> dict:
    out = {}
    for n in sizes:
        scenario = resolve("large", robots=n)
        world = setup(scenario)
        state = initial(scenario, world)
        pairs = geometry.links(state.positions, scenario.params.d_max)
        out[n] = {
            "links_ms": round(
                1e3 * best_of(lambda: geometry.links(state.positions, scenario.params.d_max), repeats), 2
            ),
            "component_count_ms": round(1e3 * best_of(lambda: geometry.component_count(n, pairs), repeats), 2),
            "scipy_components_ms": round(1e3 * best_of(lambda: geometry.components(n, pairs), repeats), 2),
            "sensing_us": round(1e6 * best_of(lambda: observation(world, state), repeats), 1),
        }
    return out


EIGVALSH = (
    "import os, time, numpy as np; from tether import geometry; from tether.scenario import resolve;"
    "from world.model import initial, setup; from scipy.sparse.csgraph import laplacian;"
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


def compressed(repeats: int = 5) -> dict:
    """A chunk's worth of mirror messages (the paper's first ticks), compressed both ways."""
    _, items = traffic(resolve("paper"), 90)
    chunk = b"".join(
        mirror.reading_proto(Reading.decode(p)) if kind == READING else mirror.command_proto(Command.decode(p))
        for kind, _, _, p, _ in items
    )[: 1 << 20]
    level1 = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
    return {
        "chunk_bytes": len(chunk),
        "level": ZSTD_LEVEL,
        "level_ms": round(1e3 * best_of(lambda: level1.compress(chunk), repeats), 2),
        "default_ms": round(1e3 * best_of(lambda: zstandard.compress(chunk), repeats), 2),
        "level_bytes": len(level1.compress(chunk)),
        "default_bytes": len(zstandard.compress(chunk)),
    }


def main() -> None:
    results = {
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "declarations_seconds": declarations(),
        "waiting": waiting(),
        "lambda2": lambda2(),
        "mirror": mirrored(),
        "audit": audit(),
        "agent_batch": agent_batch(),
        "geometry": geometric(),
        "openblas": openblas(),
        "zstd": compressed(),
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "micro.json").write_text(json.dumps(results, indent=1) + "\n")
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
