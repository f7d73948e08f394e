"""Checks docs/scaling.md's model against hosts this machine can build (network namespaces on a
bridge, tests/system/hosts.py; needs root): the world and the monitor on host 0, K agents each on
a host of its own, every agent a zenoh peer connecting to the world. For each N and K it runs one
real run and writes the world's rate beside the one the model predicts from the per-process CPU
that `make bench` measured (bench/results/bench.json, `cpu_breakdown_ms_per_tick`). Here every
"host" shares the same cores, so the model's rate is 1 / max(the world's CPU plus one agent's
share, all the CPU of a tick divided by the cores).

    .venv/bin/python tools/scaling_check.py [--sizes 256,1024] [--hosts 1,2] [--ticks 300]
        (writes bench/results/scaling.json)"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "system"))
from hosts import Hosts  # noqa: E402

OUT = ROOT / "bench" / "results" / "scaling.json"
CORES = os.cpu_count() or 2


def cpu(robots: int) -> dict:
    """bench.json's CPU per tick (ms) of the world, all agents and the monitor at `robots`."""
    bench = json.loads((ROOT / "bench" / "results" / "bench.json").read_text())
    for row in bench["results"]:
        if row["robots"] == robots:
            return row["cpu_breakdown_ms_per_tick"]
    raise SystemExit(f"bench/results/bench.json has no row for {robots} robots: run make bench first")


def predicted(c: dict, agents: int) -> float:
    """Ticks per second by the model, every process on this machine's cores: the world's CPU and
    one agent's share are serial in a tick; all of it shares the cores."""
    serial = c["world"] + c["agents"] / agents
    total = c["world"] + c["agents"] + c["monitor"] + c.get("monitor_helpers", 0.0)
    return 1000.0 / max(serial, total / CORES)


def cpu_seconds(pid: int) -> float:
    """User and system CPU seconds of a process so far (every thread), from /proc."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def progress(log: Path) -> int:
    """The last tick the world's progress lines reported."""
    ticks = [
        int(line.split()[1]) for line in log.read_text(errors="replace").splitlines() if line.startswith("progress ")
    ]
    return ticks[-1] if ticks else -1


def measured(robots: int, agents: int, ticks: int, folder: Path) -> dict:
    """One run across the hosts: its rate, and each role's CPU per tick between 20 % and 90 % of
    the ticks (start-up and the end left out), from /proc."""
    hosts = Hosts(agents + 1)
    try:
        world_at, monitor_at = f"tcp/{hosts.address(0)}:7447", f"tcp/{hosts.address(0)}:7448"
        scenario = ["paper"] if robots == 32 else ["large", "--robots", robots]
        summary, out = folder / f"world-{robots}-{agents}.json", folder / f"world-{robots}-{agents}.out"
        with open(folder / f"run-{robots}-{agents}.log", "wb") as log, open(out, "wb") as lines:
            world = hosts.start(
                0, lines, "world", *scenario, "--ticks", ticks, "--run", "scale", "--listen", world_at,
                "--monitors", 1, "--summary", summary, "--start-timeout", 600, "--progress",
            )  # fmt: skip
            monitor = hosts.start(
                0, log, "monitor", "--run", "scale", "--connect", world_at, "--listen", monitor_at,
                "--out", folder / f"scale-{robots}-{agents}.mcap",
            )  # fmt: skip
            share, crew = -(-robots // agents), []
            for k in range(agents):
                robots_of = f"{k * share}-{min(robots, (k + 1) * share) - 1}"
                connect = ("--connect", world_at, "--connect", monitor_at)
                crew.append(hosts.start(k + 1, log, "agent", "--run", "scale", "--robots", robots_of, *connect))
            roles = {"world": [world], "agents": crew, "monitor": [monitor]}
            marks = []
            for at in (0.2 * ticks, 0.9 * ticks):
                while progress(out) < at and world.poll() is None:
                    time.sleep(0.05)
                tick, clock = progress(out), time.monotonic()
                marks.append((tick, clock, {role: sum(cpu_seconds(p.pid) for p in ps) for role, ps in roles.items()}))
            code = world.wait(timeout=1800)
        if code != 0:
            raise SystemExit(f"the world ended with {code}: see {folder}")
        (t0, c0, u0), (t1, c1, u1) = marks
        per_tick = {role: round(1000 * (u1[role] - u0[role]) / (t1 - t0), 3) for role in roles}
        return {"ticks_per_second": round((t1 - t0) / (c1 - c0), 2), "cpu_ms_per_tick_here": per_tick}
    finally:
        hosts.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="256,1024")
    parser.add_argument("--hosts", default="1,2")
    parser.add_argument("--ticks", type=int, default=300)
    args = parser.parse_args()
    folder = Path(os.environ.get("TMPDIR", "/tmp")) / f"scaling-{os.getpid()}"
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for robots in map(int, args.sizes.split(",")):
        for agents in map(int, args.hosts.split(",")):
            bench = cpu(robots)
            got = measured(robots, agents, args.ticks, folder)
            row = {
                "robots": robots,
                "agent_hosts": agents,
                "ticks": args.ticks,
                "cpu_ms_per_tick_bench": bench,
                "predicted_from_bench": round(predicted(bench, agents), 2),
                "predicted_from_here": round(predicted(got["cpu_ms_per_tick_here"], agents), 2),
                **got,
            }
            row["measured_over_predicted_here"] = round(row["ticks_per_second"] / row["predicted_from_here"], 3)
            rows.append(row)
            print(json.dumps(row), flush=True)
    OUT.write_text(json.dumps({"date": time.strftime("%Y-%m-%d %H:%M"), "cores": CORES, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
