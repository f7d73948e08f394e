"""Measure the bound modes in process (no bus): every figure of docs/safe-bound.md.

    .venv/bin/python tools/measure_bounds.py [--seeds 0-4] [--jobs 2] [--out docs/results/bounds.json]

`paper`: the built-in scenario (its scatter drawn from each seed) under bound strict, corner and
safe, sensing errors uniform (the paper's model) and extreme (every error at ±its bound); links at
the marks, link breaks, disconnected ticks. `deadlock`: the 4×4 lattice at spacing d_m under
strict, corner and safe, with the scenario's own perfect sensing ('none') and with uniform and
extreme errors: robots moved, how far, link lengths and links over time. Writes JSON, a PNG of the
in-process Fig. 6 curves (if matplotlib is installed) and prints markdown tables."""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from tether import geometry
from tether.options import indices
from tether.scenario import builtin
from tether.sim import simulate

MODES = ("strict", "corner", "safe")
PAPER_NOISES = ("uniform", "extreme")
DEADLOCK_NOISES = ("none", "uniform", "extreme")
MARKS = (0, 50, 100, 130, 300, 600, 1000, 4633)
DEADLOCK_MARKS = (0, 1, 5, 10, 20, 50, 100, 200)
MOVED = 1e-9
"""A robot has moved once it is farther than this from its start (world units)."""


def paper_run(job: tuple[int, str, str]) -> dict:
    seed, bound, noise = job
    started = time.perf_counter()
    result = simulate(builtin("paper", seed=seed, bound=bound), noise=noise)
    links = np.array(result.links)
    above = np.flatnonzero(links >= 400)
    return {
        "seed": seed,
        "bound": bound,
        "noise": noise,
        "ticks": len(links) - 1,
        "links_at": {str(t): int(links[t]) for t in MARKS if t < len(links)},
        "first_at_400": int(above[0]) if len(above) else None,
        "max_links": int(links.max()),
        "link_breaks": result.tally.link_breaks,
        "disconnected_ticks": result.tally.disconnected_ticks,
        "max_components": result.tally.max_components,
        "curve_every_10": links[::10].tolist(),
        "seconds": round(time.perf_counter() - started, 1),
    }


def _link_lengths(positions: np.ndarray, d_max: float) -> np.ndarray:
    pairs = geometry.links(positions, d_max)
    return np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1)


def deadlock_run(job: tuple[str, str]) -> dict:
    bound, noise = job
    scenario = builtin("deadlock", bound=bound)
    result = simulate(scenario, keep_positions=True, noise=noise, corners=True)
    trail, d_max = result.trail(), scenario.params.d_max
    moved = np.linalg.norm(trail - trail[0], axis=2) > MOVED
    ever = moved.any(axis=0)
    first = np.where(ever, moved.argmax(axis=0), -1)
    shape = trail - trail.mean(axis=1, keepdims=True)  # positions relative to the group's centroid
    drift = np.linalg.norm(shape[-1] - shape[0], axis=1)
    path = np.linalg.norm(np.diff(trail, axis=0), axis=2).sum(axis=0)
    marks = [t for t in DEADLOCK_MARKS if t < len(trail)]
    lengths = {t: _link_lengths(trail[t], d_max) for t in marks}
    return {
        "bound": bound,
        "noise": noise,
        "robots": scenario.robots,
        "ticks": len(trail) - 1,
        "corners_tick0": result.corners[0] if result.corners else 0,
        "moved_by": {str(t): int(moved[t].sum()) for t in marks},
        "robots_ever_moved": int(ever.sum()),
        "first_move_tick": sorted(int(f) for f in first if f >= 0),
        "links_at": {str(t): int(result.links[t]) for t in marks},
        "mean_link_length_at": {str(t): round(float(lengths[t].mean()), 4) for t in marks},
        "max_link_length_at": {str(t): round(float(lengths[t].max()), 4) for t in marks},
        "rms_radius_at": {str(t): round(float(np.sqrt((shape[t] ** 2).sum(axis=1).mean())), 4) for t in marks},
        "shape_change_max": round(float(drift.max()), 4),
        "shape_change_median": round(float(np.median(drift)), 4),
        "path_length_total": round(float(path.sum()), 4),
        "path_length_max": round(float(path.max()), 4),
        "link_breaks": result.tally.link_breaks,
        "disconnected_ticks": result.tally.disconnected_ticks,
    }


def plot(paper: list[dict], out: Path) -> bool:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    colours = {"strict": "tab:blue", "corner": "tab:red", "safe": "tab:green"}
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for run in paper:
        if run["noise"] != "uniform":
            continue
        ticks = np.arange(len(run["curve_every_10"])) * 10
        label = run["bound"] if run["seed"] == min(r["seed"] for r in paper) else None
        ax.plot(ticks, run["curve_every_10"], color=colours[run["bound"]], lw=1.0, alpha=0.8, label=label)
    ax.axhline(400, color="grey", lw=0.6, ls=":")
    ax.set_xlabel("iteration")
    ax.set_ylabel("links")
    ax.set_ylim(0, 496)
    ax.set_title("paper scenario in process (uniform errors): links over time, one line per seed")
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return True


def tables(data: dict) -> str:
    lines = [
        "| bound | noise | seed | "
        + " | ".join(f"t={t}" for t in MARKS)
        + " | first ≥ 400 | breaks | disconnected ticks |",
        "|" + "---|" * (len(MARKS) + 6),
    ]
    for r in data["paper"]:
        lines.append(
            f"| {r['bound']} | {r['noise']} | {r['seed']} | "
            + " | ".join(str(r["links_at"].get(str(t), "")) for t in MARKS)
            + f" | {r['first_at_400']} | {r['link_breaks']} | {r['disconnected_ticks']} |"
        )
    lines += [
        "",
        "| bound | noise | moved by t="
        + "/".join(map(str, DEADLOCK_MARKS[1:]))
        + " | mean link length t="
        + "/".join(map(str, DEADLOCK_MARKS))
        + " | links | shape change max | path total | breaks |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in data["deadlock"]:
        lines.append(
            f"| {r['bound']} | {r['noise']} | "
            + "/".join(str(v) for k, v in r["moved_by"].items() if k != "0")
            + " | "
            + "/".join(f"{v:.2f}" for v in r["mean_link_length_at"].values())
            + f" | {r['links_at']['0']}→{list(r['links_at'].values())[-1]} | {r['shape_change_max']:.2f}"
            f" | {r['path_length_total']:.2f} | {r['link_breaks']} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="0-4", help="paper scenario seeds, e.g. 0-4 or 0,3,7")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    parser.add_argument("--out", type=Path, default=Path("docs/results/bounds.json"))
    args = parser.parse_args()
    seeds = indices(args.seeds, "--seeds")
    paper_jobs = [(seed, bound, noise) for noise in PAPER_NOISES for bound in MODES for seed in seeds]
    deadlock_jobs = [(bound, noise) for noise in DEADLOCK_NOISES for bound in MODES]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        deadlock = list(pool.map(deadlock_run, deadlock_jobs))
        paper = list(pool.map(paper_run, paper_jobs))
    data = {
        "generated_by": "tools/measure_bounds.py",
        "seeds": seeds,
        "marks": list(MARKS),
        "deadlock_marks": list(DEADLOCK_MARKS),
        "paper": paper,
        "deadlock": deadlock,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    if plot(paper, args.out.with_name("bounds-paper.png")):
        print(f"wrote {args.out.with_name('bounds-paper.png')}")
    print(f"wrote {args.out}\n")
    print(tables(data))


if __name__ == "__main__":
    main()
