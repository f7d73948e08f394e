"""`make bench-dora`: the ceiling's exchange on dora-rs, for each size, in fresh processes.

python -m bench.dora --dora .venv-dora/bin/dora --sizes 32,256,1024 --repeats 3"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from bench.dora import dataflow

TICKS = {32: 400, 256: 100, 1024: 30}


def run(dora: str, robots: int, agents: int, ticks: int, timeout: float, policy: str | None = None) -> dict:
    """One `dora run` of the dataflow; the world node's measurement, or why there is none."""
    dora = str(Path(dora).resolve())  # the run's own directory is its working directory
    with tempfile.TemporaryDirectory() as tmp:
        out, spec = Path(tmp) / "result.json", Path(tmp) / "dataflow.yml"
        spec.write_text(dataflow(robots, agents, ticks, out, policy))
        env = {**os.environ, "PATH": f"{Path(dora).parent}:{os.environ.get('PATH', '')}"}
        started = time.perf_counter()
        try:
            done = subprocess.run(
                [dora, "run", str(spec)], cwd=tmp, env=env, capture_output=True, text=True, timeout=timeout
            )
            failure = (
                None if out.exists() else f"no result (exit {done.returncode}): {cause(done.stdout + done.stderr)}"
            )
        except subprocess.TimeoutExpired:
            failure = f"no result within {timeout:g} s"
        wall = time.perf_counter() - started
        if failure is not None:
            return {"complete": False, "failure": failure, "wall_seconds": wall}
        return {**json.loads(out.read_text()), "complete": True, "wall_seconds": wall}


def cause(log: str) -> str:
    """dora's own reason for a failed run: the line after its first "Caused by:", else the log's end."""
    lines = [line.strip() for line in log.splitlines()]
    for k, line in enumerate(lines):
        if line == "Caused by:" and k + 1 < len(lines):
            return next((later for later in lines[k + 1 :] if later), "")
    return log[-500:]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dora", default=".venv-dora/bin/dora")
    parser.add_argument("--sizes", default="32,256,1024")
    parser.add_argument("--agents", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument(
        "--policies",
        default="default,backpressure",
        help="inputs' queue_policy: dora's default (drop the oldest) and/or backpressure",
    )
    parser.add_argument("--out", type=Path, default=Path("bench/results/dora.json"))
    args = parser.parse_args()
    rows = []
    for policy, robots in [(p, int(n)) for p in args.policies.split(",") for n in args.sizes.split(",")]:
        chosen = None if policy == "default" else policy
        runs = [
            run(args.dora, robots, args.agents, TICKS.get(robots, 30), args.timeout, chosen)
            for _ in range(args.repeats)
        ]
        done = [r for r in runs if r["complete"]]
        row = {
            "policy": policy,
            "robots": robots,
            "agents": args.agents,
            "ticks": TICKS.get(robots, 30),
            "runs": runs,
            "complete": len(done),
            "ticks_per_second": statistics.median(r["ticks_per_second"] for r in done) if done else None,
            "median_tick_ticks_per_second": (
                statistics.median(r["median_tick_ticks_per_second"] for r in done) if done else None
            ),
            "stalled_ticks": sum(r["stalled_ticks"] for r in done),
        }
        print(
            f"{policy} N={robots}: {row['complete']}/{args.repeats} complete, {row['ticks_per_second']} ticks/s, "
            f"{row['stalled_ticks']} stalled ticks",
            flush=True,
        )
        rows.append(row)
    machine = {
        "cpus": os.cpu_count(),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "dora-rs": version("dora-rs", args.dora),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"machine": machine, "results": rows}, indent=1) + "\n")
    print(f"wrote {args.out}")


def version(package: str, dora: str) -> str:
    """The package's version in dora's own environment ("" if it cannot be asked)."""
    python = Path(dora).parent / "python"
    try:
        return subprocess.run(
            [str(python), "-c", f"import importlib.metadata as m; print(m.version({package!r}))"],
            capture_output=True,
            text=True,
            timeout=60,
        ).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        return ""


if __name__ == "__main__":
    main()
