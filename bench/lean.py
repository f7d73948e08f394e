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


def run(robots: int, agents: int, ticks: int) -> dict:
    """One run of at most `ticks` ticks after its warm-up (or a time cap that grows with N);
    returns its ticks per second and CPU milliseconds per tick, world and agents summed."""
    seconds = 3.0 if robots <= 256 else 20.0 if robots <= 1024 else 60.0
    cmd = [sys.executable, SCRIPT, "--n", str(robots), "--k", str(agents), "--runs", "1"]
    cmd += ["--seconds", str(seconds), "--max-ticks", str(ticks), "--warmup", str(min(20, max(3, ticks // 10)))]
    proc = subprocess.run(cmd, cwd=HOME, capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        raise RuntimeError(f"lean ceiling failed: {proc.stderr[-2000:]}")
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    if result.get("failed"):
        raise RuntimeError(f"lean ceiling failed: {result['failed']}")
    rate = result["ticks_per_s"]["median"]
    busy = sum(result.get("cpu_world", [])) + sum(result.get("cpu_agents", []))  # cores in use while ticking
    return {
        "ticks_per_second": rate,
        "ticks": sum(result["ticks_counted"]),
        "cpu_ms_per_tick": 1e3 * busy / rate,
        "command": cmd[1:],
        "raw": result,
    }
