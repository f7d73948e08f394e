"""`make bench`: for each swarm size, tether (a real `tether run`, recording everything), tether
with the lean log (LEAN), the bare run (world and agents alone, no monitor: bench/bare.py), the
ceiling (raw zenoh lockstep of the same pattern, with a monitor role: bench/ceiling.py), the lean
ceiling (the minimal lockstep outside the project, no monitor: bench/lean.py), the floor (in
process, no bus, with λ2) and `tether sim` (in process, as the command runs it), each in fresh
processes (bench/runs.py), medians of --repeats runs (bench/measure.py), with each process's CPU
time over the ticks, its peak RSS, the monitor's RSS growth per tick and how far behind the world
it was. Writes bench/results/bench.json and bench/results/bench.md (bench/report.py).

    python -m bench [--sizes 32,256,1024,10000] [--repeats 3] [--agents 2] [--quick]"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import tether.blas  # noqa: F401 (first: OpenBLAS on one thread, as in every tether process)
from bench.measure import measure
from bench.report import table, write

RESULTS = Path(__file__).resolve().parent / "results"


def log(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", default="32,256,1024,10000")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--agents", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="fewer ticks per run")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    rows: list[dict] = []
    for robots in (int(n) for n in args.sizes.split(",")):
        log(f"N = {robots}")
        rows.append(measure(robots, args.agents, args.repeats, args.quick, log))
        write(args.out, rows)  # after each size, so that a size that fails leaves the others' results
    print(table(rows))


if __name__ == "__main__":
    main()
