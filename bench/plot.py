"""The bench's figure: ticks per second against N, log–log, for tether, the bare run, the ceiling,
the floor (`tether sim`) and dora-rs with backpressure, from bench/results/bench.json and
dora.json (if `make bench-dora` has run): docs/figures/bench-rates.png.

    python -m bench.plot"""

from __future__ import annotations

import json
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
FIGURE = Path(__file__).resolve().parents[1] / "docs" / "figures" / "bench-rates.png"
SERIES = (
    ("floor_ticks_per_second", "floor: tether sim, one process, no bus", "tab:green", "s"),
    ("ceiling_ticks_per_second", "ceiling: the exchange alone on zenoh, no work", "0.3", "^"),
    ("tether_ticks_per_second", "tether run (default log)", "tab:blue", "o"),
    ("bare_ticks_per_second", "bare: world and agents, no monitor", "tab:cyan", "v"),
)


def dora_rates(path: Path) -> dict[int, float]:
    """dora-rs with backpressure (queue_policy 'backpressure'), by N, where it completed."""
    if not path.exists():
        return {}
    rows = json.loads(path.read_text())["results"]
    return {r["robots"]: r["ticks_per_second"] for r in rows if r["policy"] == "backpressure" and r.get("complete")}


def plot(bench: Path = RESULTS / "bench.json", dora: Path = RESULTS / "dora.json", out: Path = FIGURE) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = json.loads(bench.read_text())
    rows = sorted(data["results"], key=lambda r: r["robots"])
    sizes = [r["robots"] for r in rows]
    fig, ax = plt.subplots(figsize=(7, 5), dpi=130)
    for key, label, color, marker in SERIES:
        ax.plot(sizes, [r[key] for r in rows], marker=marker, color=color, label=label, linewidth=1.2)
    others = dora_rates(dora)
    if others:
        n = sorted(others)
        ax.plot(n, [others[k] for k in n], marker="x", color="tab:red", linestyle="--", label="dora-rs, backpressure")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("robots N")
    ax.set_ylabel("ticks per second")
    ax.grid(True, which="both", linewidth=0.3, alpha=0.5)
    ax.legend(fontsize=8)
    ax.set_title(f"tether and its bounds, {data['machine']['cpus']} cores, {data['machine']['date'][:16]}", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


if __name__ == "__main__":
    print(plot())
