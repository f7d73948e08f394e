"""Time a `tether run` from outside: when each of its processes started and ended, the whole
command's wall time, and issue 24's start-up (that wall time less the world's ticking time, from
the run's summary). It polls /proc every 20 ms, so each time is good to about that.

    .venv/bin/python tools/lifetimes.py .venv/bin/tether run large --robots 10000 --agents 2 \\
        --ticks 3 --summary l.json --out l.mcap -q
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

ROLES = ("world", "monitor", "agent")


def _child(pid: str, parent: int) -> str | None:
    """The role of process `pid` if it is a child of `parent` (else None)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        words = Path(f"/proc/{pid}/cmdline").read_text().split("\0")
    except OSError:
        return None
    if int(stat[1]) != parent:  # (stat's fields after the name: state, ppid, ...)
        return None
    return next((w for w in words if w in ROLES), "?")


def _gone(pid: str) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def main(argv: list[str]) -> None:
    command = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    began = time.monotonic()
    started: dict[str, tuple[str, float]] = {}
    ended: dict[str, float] = {}
    while command.poll() is None:
        now = time.monotonic() - began
        for pid in (p.name for p in Path("/proc").iterdir() if p.name.isdigit() and p.name not in started):
            role = _child(pid, command.pid)
            if role is not None:
                started[pid] = (role, now)
        for pid in started.keys() - ended.keys():
            if _gone(pid):
                ended[pid] = now
        time.sleep(0.02)
    wall = time.monotonic() - began
    for pid, (role, at) in started.items():
        print(f"{role:8} started {at:6.2f} s, ended {ended.get(pid, wall):6.2f} s")
    print(f"command  ended {wall:6.2f} s (exit code {command.returncode})")
    if "--summary" in argv:
        summary = json.loads(Path(argv[argv.index("--summary") + 1]).read_text())
        print(
            f"wall less ticking {wall - summary['world_seconds']:.2f} s; "
            f"launch to tick 0 {summary['startup_seconds']:.2f} s"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
