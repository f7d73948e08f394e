"""Checks docs/scaling.md's model against hosts this machine can build (network namespaces on a
bridge, tests/system/hosts.py; needs root): the world and the monitor on host 0, K agents each on
a host of its own, every agent a zenoh peer connecting to the world. For each N and K it runs one
real run and writes the world's rate beside the one the model predicts for this machine, from
`bench.work` measured in the same sitting: every process shares the same 2 cores, so the model's
rate here is 1 / max(the critical path, all the CPU of a tick ÷ 2 cores).

    .venv/bin/python tools/scaling_check.py [--sizes 256,1024] [--hosts 1,2] [--ticks 300]
        (writes bench/results/scaling.json)"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "system"))
from hosts import Hosts  # noqa: E402

OUT = ROOT / "bench" / "results" / "scaling.json"
CORES = os.cpu_count() or 2


def work(robots: int, agents: int, ticks: int) -> dict:
    """bench.work's CPU per role and tick (ms), in a fresh process."""
    out = subprocess.run(
        [sys.executable, "-m", "bench.work", "--robots", str(robots), "--agents", str(agents), "--ticks", str(ticks)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def predicted(w: dict, agents: int, ceiling_cpu_ms: float) -> float:
    """Ticks per second on this machine by the model: every process on the same cores."""
    critical = w["world_ms_per_tick"] + w["agents_ms_per_tick"] / agents
    total = w["world_ms_per_tick"] + w["agents_ms_per_tick"] + w["monitor"] + ceiling_cpu_ms
    return 1000.0 / max(critical, total / CORES)


def measured(robots: int, agents: int, ticks: int, folder: Path) -> dict:
    hosts = Hosts(agents + 1)
    try:
        world_at = f"tcp/{hosts.address(0)}:7447"
        scenario = ["paper"] if robots == 32 else ["large", "--robots", robots]
        summary = folder / f"world-{robots}-{agents}.json"
        with open(folder / f"run-{robots}-{agents}.log", "wb") as log:
            world = hosts.start(
                0, log, "world", *scenario, "--ticks", ticks, "--run", "scale", "--listen", world_at,
                "--monitors", 1, "--summary", summary, "--start-timeout", 600,
            )  # fmt: skip
            hosts.start(
                0, log, "monitor", "--run", "scale", "--connect", world_at, "--listen", f"tcp/{hosts.address(0)}:7448",
                "--out", folder / f"scale-{robots}-{agents}.mcap",
            )  # fmt: skip
            share = -(-robots // agents)
            for k in range(agents):
                robots_of = f"{k * share}-{min(robots, (k + 1) * share) - 1}"
                hosts.start(k + 1, log, "agent", "--run", "scale", "--robots", robots_of, "--connect", world_at)
            code = world.wait(timeout=1800)
        if code != 0:
            raise SystemExit(f"the world ended with {code}: see {folder}/run-{robots}-{agents}.log")
        status = json.loads(summary.read_text())
        return {"ticks_per_second": round(status["tick"] / status["seconds"], 2), "held_steps": status["held_steps"]}
    finally:
        hosts.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="256,1024")
    parser.add_argument("--hosts", default="1,2")
    parser.add_argument("--ticks", type=int, default=300)
    parser.add_argument("--ceiling-cpu-ms", type=float, default=None, help="the ceiling's CPU per tick (bench.json)")
    args = parser.parse_args()
    folder = Path(os.environ.get("TMPDIR", "/tmp")) / f"scaling-{os.getpid()}"
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for robots in map(int, args.sizes.split(",")):
        for agents in map(int, args.hosts.split(",")):
            w = work(robots, agents, min(args.ticks, 100))
            ceiling = args.ceiling_cpu_ms if args.ceiling_cpu_ms is not None else 0.0
            got = measured(robots, agents, args.ticks, folder)
            row = {
                "robots": robots,
                "agent_hosts": agents,
                "ticks": args.ticks,
                "work_ms_per_tick": w,
                "predicted_ticks_per_second": round(predicted(w, agents, ceiling), 2),
                **got,
            }
            row["measured_over_predicted"] = round(row["ticks_per_second"] / row["predicted_ticks_per_second"], 3)
            rows.append(row)
            print(json.dumps(row), flush=True)
    OUT.write_text(json.dumps({"date": time.strftime("%Y-%m-%d %H:%M"), "cores": CORES, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
