"""docs/results.md's "Plug-in laws" table from the runs `tether sweep` wrote (docs/results/laws.json):
per law and leader speed, means over the seeds with [min, max], written between the doc's laws
markers.

    tether sweep paper --laws rng,corner,ando,gradient --seeds 0-9 --set leader_speed=0.05,0.1 \\
        --ticks 1000 --out docs/results/laws
    .venv/bin/python tools/laws_table.py [--from docs/results/laws.json]"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS, DOC = ROOT / "docs" / "results" / "laws.json", ROOT / "docs" / "results.md"
BEGIN, END = "<!-- laws:begin (tools/laws_table.py) -->", "<!-- laws:end -->"


def _spread(values: list, digits: int | None = None) -> str:
    """'mean [min, max]' (the mean alone when every value is the same), rounded to `digits`."""

    def shown(x: float) -> str:
        return f"{x:.1f}" if digits is None else str(round(x, digits))

    lo, hi = min(values), max(values)
    mean = shown(statistics.mean(values))
    return (
        mean
        if lo == hi
        else f"{mean} [{lo if digits is None else round(lo, digits)}, {hi if digits is None else round(hi, digits)}]"
    )


def table(runs: list[dict]) -> str:
    groups: dict[tuple[str, float], list[dict]] = {}
    for r in runs:
        groups.setdefault((r["law"], json.loads(r["settings"]).get("leader_speed")), []).append(r)
    lines = [
        "| law | leader speed | links at {ticks} | links broken | runs disconnected | disconnected ticks "
        "| leader travel |",
        "|---|---|---|---|---|---|---|",
    ]
    ticks = {r["ticks"] for r in runs}
    lines[0] = lines[0].format(ticks="/".join(map(str, sorted(ticks))))
    for (law, speed), chosen in groups.items():
        disconnected = [r["disconnected_ticks"] for r in chosen]
        lines.append(
            f"| `{law}` | {speed:g} | {_spread([r['links_final'] for r in chosen])} | "
            f"{_spread([r['link_breaks'] for r in chosen])} | {sum(d > 0 for d in disconnected)} | "
            f"{'0' if not any(disconnected) else f'[{min(disconnected)}, {max(disconnected)}]'} | "
            f"{_spread([r['leader_travel'] for r in chosen], 3)} |"
        )
    return "\n".join(lines)


def fill(doc: str, runs: list[dict]) -> str:
    """docs/results.md with the table between its laws markers rendered from `runs`."""
    before, rest = doc.split(BEGIN, 1)
    _, after = rest.split(END, 1)
    return f"{before}{BEGIN}\n{table(runs)}\n{END}{after}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--from", dest="source", type=Path, default=RESULTS, help="the JSON `tether sweep` wrote")
    args = parser.parse_args()
    DOC.write_text(fill(DOC.read_text(), json.loads(args.source.read_text())))
    print(f"wrote the laws table of {DOC}")


if __name__ == "__main__":
    main()
