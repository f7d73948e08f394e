"""The CPU a process spends before it joins a run: its imports of tether's warm and the kernels its
role loads (`tether.warm.warm`), in fresh processes, each role `--repeats` times, medians and
ranges; and whether scipy.linalg was loaded by then. `--checkout` measures another checkout, with
its own .venv (an older warm without `dims` warms every dimension).

    .venv/bin/python tools/startup_cpu.py --repeats 6
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
from pathlib import Path

PROBE = """
import inspect, json, sys, time
from tether.warm import Role, warm
imported = time.process_time()
role = Role(sys.argv[1])
warm(role, (2,)) if "dims" in inspect.signature(warm).parameters else warm(role)
print(json.dumps({"imports": imported, "total": time.process_time(), "scipy_linalg": "scipy.linalg" in sys.modules}))
"""
ROLES = ("agent", "monitor", "world")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkout", type=Path, default=Path(__file__).resolve().parents[1])
    parser.add_argument("--repeats", type=int, default=6)
    args = parser.parse_args()
    runs: dict[str, list[dict]] = {role: [] for role in ROLES}
    for _ in range(args.repeats):
        for role in ROLES:
            python = args.checkout / ".venv" / "bin" / "python"
            out = subprocess.run(
                [python, "-c", PROBE, role], capture_output=True, text=True, check=True, cwd=args.checkout
            )
            runs[role].append(json.loads(out.stdout))
    for role, rows in runs.items():
        total, imports = [r["total"] for r in rows], [r["imports"] for r in rows]
        print(
            f"{role:8} CPU {statistics.median(total):.2f} s ({min(total):.2f}-{max(total):.2f}), "
            f"of it imports {statistics.median(imports):.2f} s; scipy.linalg loaded in "
            f"{sum(r['scipy_linalg'] for r in rows)} of {len(rows)}"
        )


if __name__ == "__main__":
    main()
