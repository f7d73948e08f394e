"""Measure the paper's Fig. 6 (links over time) in process, for several seeds and bound modes.

    .venv/bin/python tools/paper_curve.py [--seeds 0-9] [--bound corner] [--out docs/results/paper-curve.json]
        [--from docs/results/paper-curve.json]

Writes the curves as JSON (every 10th tick, plus the marks) and, for `corner`, the table between
the paper-curve markers of docs/results.md (`--from JSON`: the table only, from a JSON)."""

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


PAPER = "| paper | 167 | | | > 400 | | | | | | | | 433 | ≈ 130 | not reported | 0 |"
"""The paper's own figures (§VI, Fig. 6), the last row of the table."""
BEGIN, END = "<!-- paper-curve:begin (tools/paper_curve.py) -->", "<!-- paper-curve:end -->"
DOC = Path(__file__).resolve().parents[1] / "docs" / "results.md"


def table(rows: list[dict]) -> str:
    """docs/results.md's Fig. 6 table from the rows `measure` returns (or their JSON)."""
    lines = [
        "| seed | " + " | ".join(f"t={t}" for t in MARKS) + " | first > 400 | breaks | disconnected |",
        "|" + "---|" * (len(MARKS) + 4),
    ]
    for r in rows:
        marks = {int(t): v for t, v in r["marks"].items()}
        lines.append(
            f"| {r['seed']} | "
            + " | ".join(str(marks.get(t, "")) for t in MARKS)
            + f" | {r['first_above_400']} | {r['link_breaks']} | {r['disconnected_ticks']} |"
        )
    return "\n".join([*lines, PAPER])


def fill(doc: str, rows: list[dict]) -> str:
    """docs/results.md with the table between its paper-curve markers rendered from `rows`."""
    before, rest = doc.split(BEGIN, 1)
    _, after = rest.split(END, 1)
    return f"{before}{BEGIN}\n{table(rows)}\n{END}{after}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--bound", default="corner")
    parser.add_argument("--out", type=Path, default=Path("docs/results/paper-curve.json"))
    parser.add_argument("--from", dest="source", type=Path, help="render docs/results.md's table from this JSON")
    args = parser.parse_args()
    if args.source is not None:
        rows = json.loads(args.source.read_text())
    else:
        rows = [measure(seed, args.bound) for seed in indices(args.seeds, "--seeds")]
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(rows, indent=1) + "\n")
    if args.bound == "corner" and BEGIN in DOC.read_text():
        DOC.write_text(fill(DOC.read_text(), rows))
    print(table(rows))


if __name__ == "__main__":
    main()
