"""The paper's §VII claim, measured in process (docs/results.md, "An open group"): "new members
[are] accepted to the group very easily" and "the departure of some members [...] does not cause
any problems [...] as long as they do not break the overall connectivity".

For each bound mode, dimension and seed, a plan of joins and leaves is drawn as the run goes: at
every REQUEST_EVERY ticks, newcomers each 0.3-0.9 d_m from a random robot that stays, and
robots that are neither the leader nor a cut vertex of the present link graph
(tether.model.group.cut_vertices), as many as SHARES says. The plan is written into the scenario ([[join]], [[leave]])
and the whole run is then `tether sim`'s own (tether.sim.simulate), whose decisions, links,
components and breaks are what this reports: a break is a link between two robots that both stay.

The travel part runs the paper's course in mode rng with joins and leaves on 10 seeds, against
the same seeds without them (the leader's free path: every step a full one, speed x ticks).
Writes docs/results/open-group.json, the tables between the open-group markers of
docs/results.md and docs/figures/open-group.png (robots and links over time, one travel seed).

    .venv/bin/python tools/open_group.py [--seeds 0-4] [--ticks 400] [--travel-seeds 0-9]
        [--travel-ticks 1500] [--jobs 2] [--from-json]   (about 3 minutes on 2 cores)
    .venv/bin/python tools/open_group.py --scale        (the world's judging at 10,000 robots)
    .venv/bin/python tools/open_group.py --bus [--seeds 0] (the claim's runs over the bus: `tether run`
        on the same plans, against the in-process run; writes docs/results/open-group-bus.json)"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS, DOC, FIGURE = (
    ROOT / "docs" / "results" / "open-group.json",
    ROOT / "docs" / "results.md",
    ROOT / "docs" / "figures" / "open-group.png",
)
BEGIN, END = "<!-- open-group:begin -->", "<!-- open-group:end -->"
BUS = ROOT / "docs" / "results" / "open-group-bus.json"
BUS_BEGIN, BUS_END = "<!-- open-group-bus:begin -->", "<!-- open-group-bus:end -->"
REQUEST_EVERY = 50
SHARES = ((3, 1), (1, 3))
"""(joins, leaves) at each request tick: the first half of a run grows the group, the second shrinks it."""
SCENARIOS = {2: "paper", 3: "paper-3d"}


def plan(scenario, ticks: int, rng: np.random.Generator) -> dict:
    """The scenario's dict with joins and leaves drawn at every REQUEST_EVERY ticks from the
    states the model reaches (the same functions as tether.sim, so the run replays them)."""
    from tether import law
    from tether.model import initial, observation, regroup, setup, transition
    from tether.model.group import cut_vertices, present_links

    world = setup(scenario)
    state = initial(scenario, world)
    params = world.params
    joins, leaves = [], []
    for tick in range(ticks):
        if tick and tick % REQUEST_EVERY == 0:
            joining, leaving = SHARES[2 * tick >= ticks]
            present = np.ones(len(state.positions), bool) if state.present is None else state.present
            members = np.flatnonzero(present)
            pairs = present_links(state.positions, present, params.d_max)
            cuts = set(cut_vertices(len(state.positions), pairs, members).tolist())
            free = [int(r) for r in members if r not in cuts and r != world.leader]
            gone = sorted(rng.choice(free, size=min(leaving, len(free)), replace=False).tolist()) if free else []
            points, staying = [], [r for r in members if r not in gone]  # (leaves apply first)
            for _ in range(joining):
                anchor = state.positions[rng.choice(staying)]
                direction = rng.normal(size=scenario.dim)
                points.append(anchor + direction / np.linalg.norm(direction) * rng.uniform(0.3, 0.9) * params.d_m)
            if gone:
                leaves.append({"tick": tick, "robots": gone})
            joins.append({"tick": tick, "positions": [p.tolist() for p in points]})
            world, state, _ = regroup(world, state, points, gone)
        steps = law.steer(params, observation(world, state).readings).steps
        state = transition(world, state, steps)
    data = scenario.to_dict()
    data["ticks"], data["join"], data["leave"] = ticks, joins, leaves
    return data


def one(job: tuple) -> dict:
    kind, dim, bound, seed, ticks, speed = job
    from tether.scenario import from_dict, resolve
    from tether.sim import simulate

    overrides = {"bound": bound, "seed": seed, "ticks": ticks, **({"leader_speed": speed} if speed else {})}
    scenario = resolve(SCENARIOS[dim], **overrides)
    started = time.perf_counter()
    data = plan(scenario, ticks, np.random.default_rng([seed, dim, 22]))
    result = simulate(from_dict(data), keep_positions=kind == "travel")
    summary = result.summary()
    refused = [d.to_json() for d in result.decisions if not d.applied]
    row = {
        "kind": kind,
        "dim": dim,
        "bound": bound,
        "seed": seed,
        "ticks": ticks,
        "robots_start": summary["robots_start"],
        "robots_end": summary["robots_end"],
        "joins": summary["joins"],
        "leaves": summary["leaves"],
        "refused": refused,
        "disconnected_ticks": summary["disconnected_ticks"],
        "link_breaks": summary["link_breaks"],
        "max_components": summary["max_components"],
        "leader_path": summary["leader_path"],
        "members": result.members,
        "links": result.links,
    }
    closed = simulate(scenario).summary()  # the same seed, no one joining or leaving
    row["closed_breaks"], row["closed_disconnected_ticks"] = closed["link_breaks"], closed["disconnected_ticks"]
    if kind == "travel":
        row["closed_leader_path"] = closed["leader_path"]
        row["free_path"] = round(scenario.params.leader_speed * ticks, 6)
        row["path_ratio"] = round(summary["leader_path"] / row["free_path"], 4)
    row["seconds"] = round(time.perf_counter() - started, 2)
    return row


def scale(robots: int = 10_000, joins: int = 100, leaves: int = 10) -> dict:
    """Seconds the world's judging takes at scale (tether.model.regroup, in process): `joins`
    newcomers in one tick in a group of `robots` (the `large` scenario), then `leaves` leaves."""
    from tether.model import initial, regroup, setup
    from tether.scenario import resolve

    scenario = resolve("large", robots=robots)
    world = setup(scenario)
    state = initial(scenario, world)
    rng = np.random.default_rng(22)
    anchors = state.positions[rng.choice(robots, joins)]
    directions = rng.normal(size=anchors.shape)
    points = anchors + 0.5 * world.params.d_m * directions / np.linalg.norm(directions, axis=1)[:, None]
    started = time.perf_counter()
    world, state, joined = regroup(world, state, list(points), ())
    middle = time.perf_counter()
    _, _, left = regroup(world, state, (), [int(r) for r in rng.choice(robots, leaves, replace=False)])
    ended = time.perf_counter()
    return {
        "robots": robots,
        "joins": sum(d.applied for d in joined),
        "join_seconds": round(middle - started, 3),
        "leaves": sum(d.applied for d in left),
        "refused_leaves": sorted(d.reason for d in left if not d.applied),
        "leave_seconds": round(ended - middle, 3),
    }


def bus(job: tuple) -> dict:
    """One claim run over the bus: the plan written as a scenario file, `tether run` on it (2
    agent processes), its summary against `tether.sim.simulate`'s on the same file."""
    import subprocess
    import sys
    import tempfile

    sys.path.insert(0, str(ROOT))
    from bench.group import toml  # (the scenario file's writer)
    from tether.scenario import resolve
    from tether.sim import simulate

    _, dim, bound, seed, ticks, _ = job
    scenario = resolve(SCENARIOS[dim], bound=bound, seed=seed, ticks=ticks)
    data = plan(scenario, ticks, np.random.default_rng([seed, dim, 22]))
    keys = ("joins", "leaves", "refusals", "disconnected_ticks", "link_breaks", "max_components", "robots_end")
    with tempfile.TemporaryDirectory() as tmp:
        path, summary = Path(tmp) / f"open-group-{bound}-{dim}d-{seed}.toml", Path(tmp) / "summary.json"
        path.write_text(toml(data))
        here = simulate(resolve(str(path))).summary()
        cmd = [sys.executable, "-m", "tether", "run", str(path), "--agents", "2", "--quiet"]
        cmd += ["--out", str(Path(tmp) / "run.mcap"), "--summary", str(summary)]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
        if proc.returncode != 0:
            raise RuntimeError(f"tether run {path.name} failed: {proc.stderr[-1500:]}")
        there = json.loads(summary.read_text())
    row = {"dim": dim, "bound": bound, "seed": seed, "ticks": ticks, "held_steps": there["held_steps"]}
    row["bus"], row["sim"] = {k: there[k] for k in keys}, {k: here[k] for k in keys}
    row["same"] = row["bus"] == row["sim"]
    return row


def bus_table(rows: list[dict]) -> str:
    out = [
        "| bound | dim | seed | joins | leaves | refused | disconnected ticks | breaks among staying robots "
        "| held steps | the same as in process |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        b = r["bus"]
        out.append(
            f"| {r['bound']} | {r['dim']}D | {r['seed']} | {b['joins']} | {b['leaves']} | "
            f"{sum(b['refusals'].values())} | {b['disconnected_ticks']} | {b['link_breaks']} | {r['held_steps']} | "
            f"{'yes' if r['same'] else 'NO'} |"
        )
    return "\n".join(out)


def seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def table(rows: list[dict]) -> str:
    out = [
        "| bound | dim | seeds | joins | leaves | refused | disconnected ticks | breaks among staying robots "
        "| the same seeds without joins and leaves: breaks, disconnected ticks |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for bound in ("strict", "safe", "rng", "corner"):
        for dim in (2, 3):
            mine = [r for r in rows if r["kind"] == "claim" and r["bound"] == bound and r["dim"] == dim]
            if not mine:
                continue
            breaks = [r["link_breaks"] for r in mine]
            reasons = sorted({d["reason"] for r in mine for d in r["refused"]})
            out.append(
                f"| {bound} | {dim}D | {len(mine)} | {sum(r['joins'] for r in mine)} | "
                f"{sum(r['leaves'] for r in mine)} | {sum(len(r['refused']) for r in mine)}"
                f"{' (' + ', '.join(reasons) + ')' if reasons else ''} | "
                f"{sum(r['disconnected_ticks'] for r in mine)} | {sum(breaks)} (max {max(breaks)} a run) | "
                f"{sum(r['closed_breaks'] for r in mine)}, {sum(r['closed_disconnected_ticks'] for r in mine)} |"
            )
    travel = [r for r in rows if r["kind"] == "travel"]
    if travel:
        out += [
            "",
            "| seed | joins | leaves | refused | disconnected ticks | breaks | leader path | free path | ratio "
            "| without joins and leaves: leader path, breaks |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for r in sorted(travel, key=lambda r: r["seed"]):
            out.append(
                f"| {r['seed']} | {r['joins']} | {r['leaves']} | {len(r['refused'])} | {r['disconnected_ticks']} | "
                f"{r['link_breaks']} | {r['leader_path']} | {r['free_path']} | {r['path_ratio']} | "
                f"{r['closed_leader_path']}, {r['closed_breaks']} |"
            )
    return "\n".join(out)


def figure(row: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, top = plt.subplots(figsize=(8, 4), dpi=130)
    ticks = np.arange(len(row["links"]))
    top.plot(ticks, row["links"], color="tab:blue", linewidth=1.0, label="links")
    top.set_ylabel("links", color="tab:blue")
    top.set_xlabel("iteration")
    count = top.twinx()
    count.step(ticks, row["members"], where="post", color="tab:orange", linewidth=1.0)
    count.set_ylabel("robots in the group", color="tab:orange")
    top.set_title(
        f"paper, rng, seed {row['seed']}: {row['joins']} joins and {row['leaves']} leaves while the leader "
        f"travels ({row['disconnected_ticks']} disconnected ticks)",
        fontsize=9,
    )
    top.grid(True, linewidth=0.3, alpha=0.5)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", default="0-4")
    parser.add_argument("--ticks", type=int, default=400)
    parser.add_argument("--bounds", default="strict,safe,rng,corner")
    parser.add_argument("--travel-seeds", default="0-9")
    parser.add_argument("--travel-ticks", type=int, default=1500)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--from-json", action="store_true", help="Only write the tables again from the JSON.")
    parser.add_argument("--scale", action="store_true", help="Only time 100 joins and 10 leaves at 10,000 robots.")
    parser.add_argument("--bus", action="store_true", help="Only the claim's runs over the bus (tether run).")
    args = parser.parse_args()
    if args.scale:
        print(json.dumps(scale()))
        return
    jobs: list[tuple[str, int, str, int, int, float | None]]
    if args.bus:
        jobs = [
            ("claim", d, b, s, args.ticks, None)
            for b in args.bounds.split(",")
            for d in (2, 3)
            for s in seeds(args.seeds)
        ]
        rows = [bus(job) for job in jobs]  # (one at a time: each run is 4 processes)
        BUS.write_text(json.dumps(rows, indent=1) + "\n")
        write(bus_table(rows), BUS_BEGIN, BUS_END)
        return
    if args.from_json:
        write(table(json.loads(RESULTS.read_text())))
        return
    jobs = [
        ("claim", dim, bound, seed, args.ticks, None)
        for bound in args.bounds.split(",")
        for dim in (2, 3)
        for seed in seeds(args.seeds)
    ]
    jobs += [("travel", 2, "rng", seed, args.travel_ticks, 0.05) for seed in seeds(args.travel_seeds)]
    with multiprocessing.Pool(args.jobs) as pool:
        rows = pool.map(one, jobs, chunksize=1)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps([{k: v for k, v in r.items() if k not in ("members", "links")} for r in rows]))
    travel = [r for r in rows if r["kind"] == "travel"]
    if travel:
        figure(min(travel, key=lambda r: r["seed"]))
    write(table(rows))


def write(text: str, begin: str = BEGIN, end: str = END) -> None:
    """The tables between the markers of docs/results.md, and on stdout."""
    doc = DOC.read_text()
    if begin in doc and end in doc:
        head, rest = doc.split(begin)
        DOC.write_text(f"{head}{begin}\n{text}\n{end}{rest.split(end, 1)[1]}")
    print(text)


if __name__ == "__main__":
    main()
