"""The bare run: tether's own world and K agents in fresh processes, with no monitor: the rate the
system would reach if the monitor cost nothing. It bounds `tether run` from above, so
bare ÷ ceiling is the most the design's world and agents allow against the bus.

    python -m bench.bare --robots N --agents K --ticks T   (prints one JSON line)"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from bench import scenario_args
from tether.launch import agent_commands, free_port, start_timeout


def run(robots: int, agents: int, ticks: int) -> dict:
    """World and agents as `tether run` starts them, minus the monitor; the world's final status."""
    name, world_at = f"bare{free_port()}", f"tcp/127.0.0.1:{free_port()}"
    tether = [sys.executable, "-m", "tether"]
    with tempfile.TemporaryDirectory() as tmp:
        summary = Path(tmp) / "world.json"
        world = subprocess.Popen(
            [
                *tether,
                "world",
                *scenario_args(robots),
                "--run",
                name,
                "--ticks",
                str(ticks),
                "--listen",
                world_at,
                "--deadline",
                "60",
                "--start-timeout",
                str(start_timeout(robots)),
                "--summary",
                str(summary),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        logs = [Path(tmp) / f"agent{k}.log" for k in range(agents)]
        sinks = [log.open("w") for log in logs]
        others = [
            subprocess.Popen([*tether, *args], stdout=subprocess.DEVNULL, stderr=sink)
            for args, sink in zip(agent_commands(name, robots, agents, [world_at]), sinks)
        ]
        lingered = []
        try:
            _, err = world.communicate(timeout=3600)
            for p, log in zip(others, logs):
                try:
                    p.wait(timeout=60)
                except subprocess.TimeoutExpired:  # the world's result stands; say so, and stop the agent
                    lingered.append(log.read_text()[-1000:])
        finally:
            procs: list[subprocess.Popen] = [world, *others]
            for p in procs:
                if p.poll() is None:
                    p.kill()
                    p.wait()
            for sink in sinks:
                sink.close()
        if world.returncode != 0 or not summary.exists():
            raise RuntimeError(f"bare world failed (exit {world.returncode}): {err[-2000:]}")
        status = json.loads(summary.read_text())
    for tail in lingered:
        print(
            f"warning: a bare agent was still running 60 s after the world finished; its log ends:\n{tail}",
            file=sys.stderr,
        )
    complete = status["phase"] == "done" and status["tick"] == ticks and not status["held_steps"]
    if not complete:
        print(
            f"warning: incomplete bare run (phase {status['phase']}, tick {status['tick']} of {ticks}, "
            f"{status['held_steps']} held steps)",
            file=sys.stderr,
        )
    return {
        "ticks": status["tick"],
        "seconds": status["seconds"],
        "ticks_per_second": status["ticks_per_second"],
        "held_steps": status["held_steps"],
        "complete": complete,
        "agents_lingered": len(lingered),
        "world_cpu_ms_per_tick": 1e3 * status["profile"].get("cpu_seconds", 0.0) / max(1, status["tick"]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=32)
    parser.add_argument("--agents", type=int, default=2)
    parser.add_argument("--ticks", type=int, default=400)
    args = parser.parse_args()
    print(json.dumps(run(args.robots, args.agents, args.ticks)))


if __name__ == "__main__":
    main()
