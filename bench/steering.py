"""Steering microbenchmark: µs per robot of `tether.law.steer` on one reading at a time against one
batch (what an agent process runs each pass; with the corner flags too, as the simulator may ask),
at about 10 neighbours per reading, 16 and 5000 readings per batch.
Prints a table and writes bench/results/steering.json. Not a test: timings are noisy.

    python -m bench.steering [--sizes 16,5000] [--neighbours 10] [--repeats 5]"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from tether import law
from tether.params import Params
from tether.readings import Readings

RESULTS = Path(__file__).resolve().parent / "results"
CASES = {  # name: (dim, params)
    "2d-corner": (2, Params(bound="corner")),  # the paper's mode
    "2d-strict": (2, Params(bound="strict")),
    "2d-safe": (2, Params(bound="safe")),
    "3d-corner": (3, Params(bound="corner")),
    "3d-safe": (3, Params(bound="safe")),
}


def readings(count: int, neighbours: int, dim: int, seed: int = 0) -> list[Readings]:
    """Readings of about `neighbours` neighbours (±2) within d_max: one in five bunched on one side
    (corners), one leader."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        m = int(rng.integers(max(0, neighbours - 2), neighbours + 3))
        ranges = rng.uniform(2.0, 13.0, m)
        bearings = rng.uniform(-math.pi, math.pi, (m, dim - 1))
        if dim == 3:
            bearings[:, 1] = np.arccos(rng.uniform(-1.0, 1.0, m))
        if k % 5 == 0:
            bearings = bearings[:1] + 0.25 * (bearings - bearings[:1])
        goal = np.eye(dim)[0] if k == 0 else None
        out.append(Readings.one(ranges, bearings, goal, dim))
    return out


def timed(fn, repeats: int) -> float:
    """Median wall seconds of fn() over `repeats` runs (after one warm-up)."""
    fn()
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def measure(case: str, size: int, neighbours: int, repeats: int) -> dict:
    dim, params = CASES[case]
    alone = readings(size, neighbours, dim)
    batch = Readings.concat(alone, dim)
    single_repeats = max(1, min(repeats, 20000 // size))
    single = timed(lambda: [law.steer(params, r) for r in alone], single_repeats)
    steps = timed(lambda: law.steer(params, batch), repeats)
    decisions = timed(lambda: law.steer(params, batch, corners=True), repeats)
    us = lambda seconds: round(seconds / size * 1e6, 2)  # noqa: E731
    return {
        "case": case,
        "dim": dim,
        "bound": params.bound,
        "cost": params.cost,
        "robots": size,
        "mean_neighbours": round(float(np.mean(batch.counts)), 2),
        "single_us_per_robot": us(single),
        "batch_steps_us_per_robot": us(steps),
        "batch_decisions_us_per_robot": us(decisions),
        "speedup": round(single / steps, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="16,5000")
    parser.add_argument("--neighbours", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cases", default=",".join(CASES))
    args = parser.parse_args()
    rows = [
        measure(case, int(size), args.neighbours, args.repeats)
        for case in args.cases.split(",")
        for size in args.sizes.split(",")
    ]
    print(f"{'case':<10} {'robots':>6} {'M':>5} {'single µs':>10} {'batch µs':>9} {'decisions µs':>12} {'speedup':>8}")
    for row in rows:
        print(
            f"{row['case']:<10} {row['robots']:>6} {row['mean_neighbours']:>5} {row['single_us_per_robot']:>10} "
            f"{row['batch_steps_us_per_robot']:>9} {row['batch_decisions_us_per_robot']:>12} {row['speedup']:>7}x"
        )
    RESULTS.mkdir(exist_ok=True)
    report = {
        "benchmark": "steering",
        "neighbours": args.neighbours,
        "repeats": args.repeats,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "results": rows,
    }
    (RESULTS / "steering.json").write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {RESULTS / 'steering.json'}")


if __name__ == "__main__":
    main()
