"""How far the group travels with its leader, by bound mode, leader speed and seed, in process
(docs/results.md, "Travel"): for each run its disconnected ticks, the leader's path against its
free path (every step a full one), the largest leader-to-centroid distance, the final links, the
breaks, and the legs of the course (cut by turns and wall reflections) the group followed
(tether.travel.followed). Writes every run to docs/results/travel.json and the table between the
travel markers of docs/results.md.

    .venv/bin/python tools/leader_travel.py [--scenarios paper,paper-3d] [--bounds strict,corner,...]
        [--speeds 0.02,0.05,0.1,0.3] [--seeds 0-9] [--ticks 4633] [--jobs 2] [--arena walls]"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS, DOC = ROOT / "docs" / "results" / "travel.json", ROOT / "docs" / "results.md"
BEGIN, END = "<!-- travel:begin -->", "<!-- travel:end -->"
WALLS = {2: [[-20.0, 60.0], [-20.0, 40.0]], 3: [[-20.0, 60.0], [-20.0, 40.0], [-20.0, 30.0]]}
"""A tighter arena ('--arena walls'), so that at these speeds the leader meets its walls."""


def one(job: tuple) -> dict:
    scenario_name, bound, speed, seed, ticks, arena, variant = job
    from tether.scenario import resolve
    from tether.sim import simulate
    from tether.travel import followed

    overrides = {"bound": bound, "leader_speed": speed, "seed": seed, "ticks": ticks, **dict(variant)}
    scenario = resolve(scenario_name, **overrides)
    if arena == "walls":
        scenario = resolve(scenario_name, **overrides, arena=WALLS[scenario.dim])
    started = time.perf_counter()
    result = simulate(scenario, keep_positions=True)
    positions, leader = result.trail(), scenario.leader
    legs = followed(positions[:, leader], positions.mean(axis=1), np.array(result.headings))
    summary = result.summary()
    free = speed * ticks
    return {
        "scenario": scenario_name,
        "arena": arena,
        "bound": bound,
        "variant": ",".join(f"{k}={v}" for k, v in variant),
        "speed": speed,
        "seed": seed,
        "ticks": ticks,
        "disconnected_ticks": summary["disconnected_ticks"],
        "links_initial": summary["links_initial"],
        "links_final": summary["links_final"],
        "link_breaks": summary["link_breaks"],
        "leader_path": summary["leader_path"],
        "free_path": round(free, 6),
        "path_ratio": round(summary["leader_path"] / free, 4) if free else None,
        "centroid_path": summary["centroid_path"],
        "max_leader_lag": summary["max_leader_lag"],
        "legs": len(legs),
        "legs_followed": sum(leg["followed"] for leg in legs),
        "legs_detail": legs,
        "seconds": round(time.perf_counter() - started, 2),
    }


def row(runs: list[dict], d_max: float = 13.0) -> str:
    r0 = runs[0]
    ratios = [r["path_ratio"] for r in runs]
    disconnected = sum(r["disconnected_ticks"] for r in runs)
    split = sum(r["disconnected_ticks"] > 0 for r in runs)
    lag = max(r["max_leader_lag"] for r in runs)
    return (
        f"| {r0['scenario']}{' (walls)' if r0['arena'] == 'walls' else ''} | {r0['bound']}"
        f"{' (' + r0['variant'] + ')' if r0.get('variant') else ''} | {r0['speed']:g} | "
        f"{len(runs)} | {disconnected}{f' ({split} runs)' if split else ''} | "
        f"{statistics.mean(ratios):.3f} (min {min(ratios):.3f}) | {lag:.1f}{' ⚠' if lag > 2 * d_max else ''} | "
        f"{statistics.mean(r['links_final'] for r in runs):.0f} | "
        f"{statistics.mean(r['link_breaks'] for r in runs):.0f} | "
        f"{sum(r['legs_followed'] for r in runs)}/{sum(r['legs'] for r in runs)} |"
    )


def table(runs: list[dict]) -> str:
    groups: dict[tuple, list[dict]] = {}
    for r in runs:
        groups.setdefault((r["scenario"], r["arena"], r["bound"], r.get("variant", ""), r["speed"]), []).append(r)
    head = (
        "| scenario | bound | leader speed | runs | disconnected ticks | leader path ÷ free path | "
        "largest leader–centroid distance | final links | breaks | legs followed |\n"
        "|---|---|---|---|---|---|---|---|---|---|"
    )
    return "\n".join([head, *(row(groups[k]) for k in groups)])


def commit() -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
        ).stdout.strip()
    except OSError:
        return "unknown"


def write(runs: list[dict], args) -> None:
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    old = json.loads(RESULTS.read_text()) if RESULTS.exists() else []
    key = lambda r: (r["scenario"], r["arena"], r["bound"], r.get("variant", ""), r["speed"], r["seed"], r["ticks"])  # noqa: E731
    fresh = {key(r) for r in runs}
    merged = [r for r in old if key(r) not in fresh] + runs
    merged.sort(
        key=lambda r: (
            r["scenario"],
            r["arena"],
            ["strict", "corner", "corner-all", "safe", "rng"].index(r["bound"]),
            r["speed"],
            r.get("variant", ""),
            r["seed"],
        )
    )
    RESULTS.write_text(json.dumps(merged, indent=1) + "\n")
    note = (
        f"`tools/leader_travel.py` at {commit()}, {time.strftime('%Y-%m-%d %H:%M')}, in process, "
        f"{merged[0]['ticks']} ticks, errors uniform; every run is in `docs/results/travel.json`."
    )
    text = DOC.read_text()
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        DOC.write_text(head + BEGIN + "\n" + note + "\n\n" + table(merged) + "\n" + END + rest.split(END, 1)[1])


def seeds(spec: str) -> list[int]:
    lo, _, hi = spec.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenarios", default="paper,paper-3d")
    parser.add_argument("--bounds", default="strict,corner,corner-all,safe,rng")
    parser.add_argument("--speeds", default="0.02,0.05,0.1,0.3")
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--ticks", type=int, default=4633)
    parser.add_argument("--arena", default="course", choices=["course", "walls"])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PARAM=VALUE",
        help="a parameter of every run, e.g. follower_certificate=joint (a variant of its mode)",
    )
    args = parser.parse_args()
    variant = tuple(tuple(item.split("=", 1)) for item in args.set)
    jobs = [
        (name, bound, float(speed), seed, args.ticks, args.arena, variant)
        for name in args.scenarios.split(",")
        for bound in args.bounds.split(",")
        for speed in args.speeds.split(",")
        for seed in seeds(args.seeds)
    ]
    with multiprocessing.get_context("spawn").Pool(args.jobs) as pool:
        runs = []
        for done in pool.imap_unordered(one, jobs):
            runs.append(done)
            print(json.dumps({k: v for k, v in done.items() if k != "legs_detail"}), flush=True)
    write(runs, args)


if __name__ == "__main__":
    main()
