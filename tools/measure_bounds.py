"""Measure the bound modes in process (no bus): every figure of docs/safe-bound.md.

    .venv/bin/python tools/measure_bounds.py [--seeds 0-4] [--jobs 2] [--out docs/results/bounds.json]
        [--doc docs/safe-bound.md] [--from bounds.json] [--bus runs/paper-safe.mcap ...]

`paper`: the built-in scenario (its scatter drawn from each seed) under bound strict, corner and
safe, sensing errors uniform (the paper's model) and extreme (every error at ±its bound); links at
the marks, link breaks, disconnected ticks. `deadlock`: the 4×4 lattice at spacing d_m under
strict, corner and safe, with the scenario's own perfect sensing ('none') and with uniform and
extreme errors: robots moved, how far, link lengths and links over time. Writes JSON, a PNG of the
in-process Fig. 6 curves (if matplotlib is installed) and the tables of docs/safe-bound.md (between
its `bounds:` and `deadlock:` markers; `--from bounds.json` renders them from a JSON without a run).
`--bus LOG...` reads the logs of the over-the-bus runs (`tether run paper --bound B`) into
docs/results/bounds-bus.json and renders its table (the `bus:` block) without a run."""

from __future__ import annotations

import argparse
import json
import textwrap
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from tether import geometry
from tether.options import indices
from tether.scenario import builtin
from tether.sim import simulate

ROOT = Path(__file__).resolve().parents[1]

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


BEGIN, END = "<!-- bounds:begin (tools/measure_bounds.py) -->", "<!-- bounds:end -->"
DEADLOCK_BEGIN, DEADLOCK_END = "<!-- deadlock:begin (tools/measure_bounds.py) -->", "<!-- deadlock:end -->"


def _span(values: list[int]) -> str:
    """'a–b' over `values` (one number when they are all equal)."""
    lo, hi = min(values), max(values)
    return f"{lo}" if lo == hi else f"{lo}–{hi}"


def _first(runs: list[dict]) -> str:
    """The ticks at which `runs` first reach 400 links, as a range ('never' for a run that does not)."""
    reached = [r["first_at_400"] for r in runs if r["first_at_400"] is not None]
    if not reached:
        return "never"
    return _span(reached) if len(reached) == len(runs) else f"{min(reached)} to never"


def _breaks(runs: list[dict]) -> str:
    breaks = [r["link_breaks"] for r in runs]
    return "no link breaks" if not any(breaks) else f"{_span(breaks)} link breaks per run"


def _wrap(item: str) -> str:
    """A list item wrapped at the doc's width."""
    return textwrap.fill(item, width=100, subsequent_indent="  ", break_on_hyphens=False)


def paper_tables(data: dict) -> str:
    """docs/safe-bound.md's `paper` tables and their summary, from measure_bounds' JSON."""
    marks = data["marks"]
    runs = data["paper"]
    uniform = [r for r in runs if r["noise"] == "uniform"]
    end, early = str(marks[-1]), "130"
    lines = [
        "### `paper`, uniform errors (the paper's model): links at tick t",
        "",
        "| bound | seed | " + " | ".join(map(str, marks)) + " | first ≥ 400 | link breaks | disconnected ticks |",
        "|" + "---|" * (len(marks) + 5),
    ]
    for r in uniform:
        bound, breaks = (
            (f"**{r['bound']}**", f"**{r['link_breaks']}**") if r["bound"] == "safe" else (r["bound"], r["link_breaks"])
        )
        first = "never" if r["first_at_400"] is None else r["first_at_400"]
        lines.append(
            f"| {bound} | {r['seed']} | "
            + " | ".join(str(r["links_at"].get(str(t), "")) for t in marks)
            + f" | {first} | {breaks} | {r['disconnected_ticks']} |"
        )
    lines += ["", "**Summary (uniform errors).**", ""]
    for bound in ("safe", "corner", "strict"):
        chosen = [r for r in uniform if r["bound"] == bound]
        at = [r["links_at"][early] for r in chosen]
        final = [r["links_at"][end] for r in chosen]
        disconnected = [r["disconnected_ticks"] for r in chosen]
        line = f"- `{bound}`: {_span(at)} links at tick {early} and {_span(final)} at the end, with {_breaks(chosen)}"
        if any(disconnected):
            line += f" and {_span(disconnected)} disconnected ticks."
        elif bound == "corner" and any(r["link_breaks"] for r in chosen):  # no proof keeps this mode connected
            line += ". The group never disconnected, but nothing guarantees that."
        else:
            line += " and no disconnected ticks."
        lines.append(_wrap(line))
    lines.append(
        "- Ticks to first reach 400 links: "
        + ", ".join(f"`{b}` {_first([r for r in uniform if r['bound'] == b])}" for b in ("safe", "corner", "strict"))
        + "."
    )
    lines += [
        "",
        "**Extreme errors** (every error at ±its bound, the worst case the proof must survive):",
        "",
        f"| bound | links at tick {early} | links at tick 600 | links at tick {end} | first ≥ 400 | link breaks |",
        "|---|---|---|---|---|---|",
    ]
    for bound in MODES:
        chosen = [r for r in runs if r["noise"] == "extreme" and r["bound"] == bound]
        lines.append(
            f"| {bound} | "
            + " | ".join(_span([r["links_at"][t] for r in chosen]) for t in (early, "600", end))
            + f" | {_first(chosen)} | {_span([r['link_breaks'] for r in chosen])} |"
        )
    disconnected = [r for r in runs if r["disconnected_ticks"]]
    lines += [
        "",
        (
            "No mode had any disconnected ticks."
            if not disconnected
            else "Disconnected ticks: "
            + ", ".join(f"{r['bound']} {r['noise']} seed {r['seed']}: {r['disconnected_ticks']}" for r in disconnected)
            + "."
        )
        + " The per-seed rows are in `bounds.json`.",
    ]
    return "\n".join(lines)


def deadlock_table(data: dict) -> str:
    """docs/safe-bound.md's `deadlock` table, from measure_bounds' JSON."""
    lines = [
        "| errors | bound | robots moved by t | mean link length at t | total path length | link breaks |",
        "|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(data["deadlock"]):
        errors = "none (the scenario's own)" if i == 0 and r["noise"] == "none" else r["noise"]
        lengths = [f"{v:.2f}" for v in r["mean_link_length_at"].values()]
        mean = f"{lengths[0]} throughout" if len(set(lengths)) == 1 else "/".join(lengths)
        path = "0" if r["path_length_total"] == 0 else f"{r['path_length_total']:.1f}"
        moved = "/".join(str(v) for k, v in r["moved_by"].items() if k != "0")
        lines.append(f"| {errors} | {r['bound']} | {moved} | {mean} | {path} | {r['link_breaks']} |")
    return "\n".join(lines)


BUS_BEGIN, BUS_END = "<!-- bus:begin (tools/measure_bounds.py --bus) -->", "<!-- bus:end -->"
BUS = ROOT / "docs" / "results" / "bounds-bus.json"


def bus_row(log: Path) -> dict:
    """One run over the bus, from its log (`tether inspect`'s reading of it): the table's figures
    and when its links first reach 400 and stay above 430."""
    from tether.monitor.analysis.inspect import read

    summary, series = read(log)
    links, ticks = np.array(series.links), np.array(series.ticks)
    above = np.flatnonzero(links >= 400)
    under = np.flatnonzero(links <= 430)
    stays = int(ticks[under[-1] + 1]) if len(under) and under[-1] + 1 < len(ticks) else None
    return {
        "log": log.name,
        **{k: summary[k] for k in ("scenario", "bound", "seed", "ticks", "agents", "phase")},
        **{k: summary[k] for k in ("links_first", "links_last", "link_breaks", "disconnected_ticks")},
        **{k: summary[k] for k in ("violations", "unaudited", "held_steps")},
        "not_whole": summary["not_whole"],
        "first_at_400": int(ticks[above[0]]) if len(above) else None,
        "above_430_from": stays if len(under) else int(ticks[0]),
    }


def bus_table(rows: list[dict]) -> str:
    """docs/safe-bound.md's over-the-bus table and the sentence on `safe`'s curve, from bounds-bus.json."""
    lines = [
        "| bound | links at start → end | link breaks | disconnected ticks | audit violations | unaudited steps |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['bound']} | {r['links_first']} → {r['links_last']} | {r['link_breaks']} | "
            f"{r['disconnected_ticks']} | {r['violations']} | {r['unaudited']} |"
        )
    lines.append("")
    for r in rows:
        if r["bound"] != "safe":
            continue
        reach = (
            "never reaches 400 links" if r["first_at_400"] is None else f"passes 400 links at tick {r['first_at_400']}"
        )
        stay = "" if r["above_430_from"] is None else f" and stays above 430 from tick {r['above_430_from']}"
        others = [o["bound"] for o in rows if o["link_breaks"] and o["bound"] != "safe"]
        lost = (
            f". Unlike `{'`, `'.join(others)}`, it never loses a link on the way."
            if not r["link_breaks"] and others
            else f", with {r['link_breaks']} link breaks."
        )
        lines.append(textwrap.fill(f"`safe` {reach}{stay}{lost}", width=100, break_on_hyphens=False))
    return "\n".join(lines)


def _fill(text: str, begin: str, end: str, body: str) -> str:
    before, rest = text.split(begin, 1)
    _, after = rest.split(end, 1)
    return f"{before}{begin}\n{body}\n{end}{after}"


def fill(doc: str, data: dict, bus: list[dict] | None = None) -> str:
    """docs/safe-bound.md with its marked blocks (`bounds:`, `deadlock:`) rendered from `data`,
    and its `bus:` block from `bus` (the rows of bounds-bus.json)."""
    doc = _fill(_fill(doc, BEGIN, END, paper_tables(data)), DEADLOCK_BEGIN, DEADLOCK_END, deadlock_table(data))
    return doc if bus is None else _fill(doc, BUS_BEGIN, BUS_END, bus_table(bus))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="0-4", help="paper scenario seeds, e.g. 0-4 or 0,3,7")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "results" / "bounds.json")
    parser.add_argument(
        "--doc", type=Path, default=ROOT / "docs" / "safe-bound.md", help="the doc whose tables to write"
    )
    parser.add_argument("--from", dest="source", type=Path, help="render the doc's tables from this JSON, run nothing")
    parser.add_argument(
        "--bus", type=Path, nargs="+", help="logs of `tether run paper --bound B`: write bounds-bus.json, run nothing"
    )
    args = parser.parse_args()
    if args.bus:
        BUS.write_text(json.dumps([bus_row(log) for log in args.bus], indent=1) + "\n")
        print(f"wrote {BUS}")
        args.source = args.source or args.out
    if args.source is not None:
        data = json.loads(args.source.read_text())
    else:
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
        print(f"wrote {args.out}")
    args.doc.write_text(fill(args.doc.read_text(), data, json.loads(BUS.read_text()) if BUS.exists() else None))
    print(f"wrote the tables of {args.doc}")


if __name__ == "__main__":
    main()
