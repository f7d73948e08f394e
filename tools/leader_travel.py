"""How far the paper's leader and group travel under a bound mode (docs/results.md).

.venv/bin/python tools/leader_travel.py [--bound corner] [--ticks 4633] [--seed 0]"""

from __future__ import annotations

import argparse

import numpy as np

from tether.scenario import builtin
from tether.sim import simulate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--bound", default="corner")
    parser.add_argument("--ticks", type=int, default=4633)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    scenario = builtin("paper", bound=args.bound, seed=args.seed)
    result = simulate(scenario, ticks=args.ticks, keep_positions=True)
    leader = result.positions[:, scenario.leader]
    path = np.linalg.norm(np.diff(leader, axis=0), axis=1).sum()
    centroid = result.positions.mean(axis=1)
    print(
        f"bound {args.bound}, seed {args.seed}, {args.ticks} ticks: leader path {path:.1f}, "
        f"net {np.linalg.norm(leader[-1] - leader[0]):.1f}; "
        f"centroid moved {np.linalg.norm(centroid[-1] - centroid[0]):.1f}; "
        f"disconnected ticks {result.tally.disconnected_ticks}"
    )


if __name__ == "__main__":
    main()
