"""The lean ceiling: the minimal raw-zenoh lockstep of the same per-robot exchange with no monitor,
kept outside the project (its README says what it does). It is run from where it lives, never
copied: `zenoh_lockstep.py --n N --k K --runs 1`, in fresh processes, with this interpreter (which
has zenoh, msgpack and numpy). TETHER_LEAN_CEILING names another copy of it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

HOME = Path(os.environ.get("TETHER_LEAN_CEILING", "/work/shared/bench/ceiling"))
SCRIPT = "zenoh_lockstep.py"


def available() -> bool:
    return (HOME / SCRIPT).is_file()


def run(robots: int, agents: int, ticks: int) -> dict | None:
    """One run of at most `ticks` ticks after its warm-up (or a time cap that grows with N);
    returns its ticks per second and CPU milliseconds per tick, world and agents summed, or None
    if it failed (its world must be up within 30 s, which a loaded machine can miss at 10,000
    robots: it declares 20,000 keys side by side), with the reason on stderr."""
    seconds = 3.0 if robots <= 256 else 20.0 if robots <= 1024 else 60.0
    cmd = [sys.executable, SCRIPT, "--n", str(robots), "--k", str(agents), "--runs", "1"]
    cmd += ["--seconds", str(seconds), "--max-ticks", str(ticks), "--warmup", str(min(20, max(3, ticks // 10)))]
    cmd += ["--run-timeout", str(120 + 10 * seconds), "--tick-timeout", str(10 + robots / 200)]
    proc = subprocess.run(cmd, cwd=HOME, capture_output=True, text=True, timeout=1800)
    lines = proc.stdout.strip().splitlines()
    result: dict = json.loads(lines[-1]) if proc.returncode == 0 and lines else {"failed": [proc.stderr[-500:]]}
    if result.get("failed") or not result.get("ticks_per_s", {}).get("runs"):
        print(f"lean ceiling at N = {robots} failed: {result.get('failed')}", file=sys.stderr)
        return None
    rate = result["ticks_per_s"]["median"]
    busy = sum(result.get("cpu_world", [])) + sum(result.get("cpu_agents", []))  # cores in use while ticking
    return {
        "ticks_per_second": rate,
        "ticks": sum(result["ticks_counted"]),
        "cpu_ms_per_tick": 1e3 * busy / rate,
        "command": cmd[1:],
        "raw": result,
    }
