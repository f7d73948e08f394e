"""Measure the paper's Fig. 6 (links over time) in process, for several seeds and bound modes.

    .venv/bin/python tools/paper_curve.py [--seeds 0-9] [--bound corner] [--out docs/results/paper-curve.json]

Prints a markdown table and writes the curves as JSON (every 10th tick, plus the marks)."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from tether.options import indices
from tether.scenario import builtin
from tether.sim import simulate

MARKS = (0, 50, 100, 130, 200, 300, 600, 1000, 2000, 3000, 4000, 4633)


def measure(seed: int, bound: str) -> dict:
    started = time.perf_counter()
    result = simulate(builtin("paper", seed=seed, bound=bound))
    links = np.array(result.links)
    above = np.flatnonzero(links > 400)
    return {
        "seed": seed,
        "bound": bound,
        "marks": {t: int(links[t]) for t in MARKS if t < len(links)},
        "first_above_400": int(above[0]) if len(above) else None,
        "link_breaks": result.tally.link_breaks,
        "disconnected_ticks": result.tally.disconnected_ticks,
        "max_links": int(links.max()),
        "curve_every_10": links[::10].tolist(),
        "seconds": round(time.perf_counter() - started, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--bound", default="corner")
    parser.add_argument("--out", type=Path, default=Path("docs/results/paper-curve.json"))
    args = parser.parse_args()
    rows = [measure(seed, args.bound) for seed in indices(args.seeds, "--seeds")]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1) + "\n")
    print("| seed | " + " | ".join(f"t={t}" for t in MARKS) + " | first > 400 | breaks | disconnected |")
    print("|" + "---|" * (len(MARKS) + 4))
    for r in rows:
        print(
            f"| {r['seed']} | "
            + " | ".join(str(r["marks"].get(t, "")) for t in MARKS)
            + f" | {r['first_above_400']} | {r['link_breaks']} | {r['disconnected_ticks']} |"
        )


if __name__ == "__main__":
    main()
