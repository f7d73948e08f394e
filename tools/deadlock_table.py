"""Measure the deadlock lattice (paper §IV, Fig. 3) under each noise and bound mode.

    .venv/bin/python tools/deadlock_table.py [--ticks 2000] [--bounds strict,corner]

Prints the markdown table of docs/results.md."""

from __future__ import annotations

import argparse

import numpy as np

from tether import geometry
from tether.scenario import builtin
from tether.sim import simulate

MARKS = (1, 10, 100)


def row(noise: str, bound: str, ticks: int) -> str:
    scenario = builtin("deadlock", noise=noise, bound=bound)
    result = simulate(scenario, ticks=ticks, keep_positions=True)
    trail = result.trail()
    moved = np.linalg.norm(trail - trail[0], axis=2) > 0
    ever = [int(moved[: t + 1].any(axis=0).sum()) for t in (*MARKS, ticks)]
    final = trail[-1]
    pairs = geometry.links(final, scenario.params.d_max)
    length = np.linalg.norm(final[pairs[:, 0]] - final[pairs[:, 1]], axis=1)
    links = sorted(set(result.links))
    return (
        f"| {noise} | {bound} | {' / '.join(map(str, ever))} | {', '.join(map(str, links))} | "
        f"{result.tally.link_breaks} | {length.min():.3f} / {length.mean():.3f} / {length.max():.3f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--bounds", default="strict,corner")
    parser.add_argument("--noises", default="none,uniform")
    args = parser.parse_args()
    print(
        f"| noise | bound | robots moved by tick {' / '.join(map(str, (*MARKS, args.ticks)))} | links | "
        "link breaks | link lengths at the end (min / mean / max) |"
    )
    print("|---|---|---|---|---|---|")
    for noise in args.noises.split(","):
        for bound in args.bounds.split(","):
            print(row(noise, bound, args.ticks))


if __name__ == "__main__":
    main()
