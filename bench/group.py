"""The open group at scale (issue 22, the paper's §VII), over the bus (`tether run`) and in process
(`tether sim`'s `tether.sim.simulate`), each in a fresh process:

- churn: joins and leaves spread over a run of 1,024 robots (the `large` scenario), JOINS newcomers
  and LEAVES leaves, a few every tick of the middle of the run; the tick rate before the first
  request, during them and after the last, and the ratios after ÷ before and during ÷ before of
  the same run;
- burst: 100 newcomers in one tick at 10,000 robots; the tick rate before and after, and how long
  the tick of the burst took (from the state before it to its own: the step that leads to it,
  the judging, the newcomers' keys and claims).

The plan is drawn in process from the states the model reaches (tether.model, as tools/open_group.py
draws it): a newcomer 0.3-0.9 d_m from a present robot, a leaving robot neither the leader nor a
cut vertex of the present link graph, so every request is applied (the summary's refusals say if
one was not). Over the bus, a tick's time is when the monitor recorded its /world/state (the
log's time); in process, when `simulate` checked it (its `on_tick`). Writes
bench/results/group.json.

    python -m bench.group [--quick] [--rows churn,burst] [--out bench/results]"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import tether.blas  # noqa: F401 (first: OpenBLAS on one thread, as in every tether process)
from bench.sizes import DECIMATE_FROM

RESULTS = Path(__file__).resolve().parent / "results"
REQUEST_SPACING = (0.3, 0.9)  # a newcomer's distance from its anchor, in d_m


def shape(row: str, quick: bool) -> dict:
    """The row's swarm and schedule: robots, the ticks before the first request, the ticks with
    requests, the ticks after the last one, the joins and the leaves."""
    if row == "churn":
        if quick:
            return {"robots": 64, "before": 8, "during": 10, "after": 8, "joins": 10, "leaves": 10}
        return {"robots": 1024, "before": 60, "during": 200, "after": 60, "joins": 500, "leaves": 500}
    if quick:
        return {"robots": 256, "before": 4, "during": 1, "after": 4, "joins": 20, "leaves": 0}
    return {"robots": 10_000, "before": 8, "during": 1, "after": 8, "joins": 100, "leaves": 0}


def spread(total: int, ticks: int) -> np.ndarray:
    """`total` requests over `ticks` ticks, as evenly as whole numbers go (counts per tick)."""
    edges = np.floor(np.linspace(0, total, ticks + 1)).astype(int)
    return np.diff(edges)


def plan(robots: int, before: int, during: int, after: int, joins: int, leaves: int, seed: int = 22) -> dict:
    """The `large` scenario's dict with `joins` newcomers and `leaves` leaves spread over the
    ticks before .. before + during - 1, drawn from the states the model reaches there."""
    from tether import law
    from tether.model import initial, observation, regroup, setup, transition
    from tether.model.group import cut_vertices, present_links
    from tether.scenario import resolve

    ticks = before + during + after
    scenario = resolve("large", robots=robots, ticks=ticks)
    world = setup(scenario)
    state = initial(scenario, world)
    params, rng = world.params, np.random.default_rng(seed)
    joining, leaving = spread(joins, during), spread(leaves, during)
    scheduled_joins, scheduled_leaves = [], []
    for tick in range(before + during):
        k = tick - before
        if k >= 0 and (joining[k] or leaving[k]):
            present = np.ones(len(state.positions), bool) if state.present is None else state.present
            members = np.flatnonzero(present)
            gone: list[int] = []
            if leaving[k]:
                pairs = present_links(state.positions, present, params.d_max)
                cuts = set(cut_vertices(len(state.positions), pairs, members).tolist())
                free = [int(r) for r in members if r not in cuts and r != world.leader]
                gone = sorted(rng.choice(free, size=min(int(leaving[k]), len(free)), replace=False).tolist())
            staying = np.setdiff1d(members, gone)
            points = []
            for _ in range(joining[k]):  # (leaves apply first)
                anchor = state.positions[rng.choice(staying)]
                direction = rng.normal(size=scenario.dim)
                gap = rng.uniform(*REQUEST_SPACING) * params.d_m
                points.append(anchor + direction / np.linalg.norm(direction) * gap)
            if gone:
                scheduled_leaves.append({"tick": tick, "robots": gone})
            if points:
                scheduled_joins.append({"tick": tick, "positions": [p.tolist() for p in points]})
            world, state, _ = regroup(world, state, points, gone)
        if tick == before + during - 1:
            break
        state = transition(world, state, law.steer(params, observation(world, state).readings).steps)
    data = scenario.to_dict()
    data["join"], data["leave"] = scheduled_joins, scheduled_leaves
    return data


def toml(data: dict) -> str:
    """A scenario dict as TOML (tomllib reads the same floats back: repr round-trips); None is
    left out, as TOML has no null."""
    top, tables, arrays = [], [], []
    for key, value in data.items():
        if value is None:
            continue
        if isinstance(value, dict):
            tables.append((key, value))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            arrays.append((key, value))
        else:
            top.append(f"{key} = {_value(value)}")
    out = top
    for key, table in tables:
        out += ["", f"[{key}]", *(f"{k} = {_value(v)}" for k, v in table.items() if v is not None)]
    for key, rows in arrays:
        for row in rows:
            out += ["", f"[[{key}]]", *(f"{k} = {_value(v)}" for k, v in row.items() if v is not None)]
    return "\n".join(out) + "\n"


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_value(v)}" for k, v in value.items() if v is not None) + "}"
    raise TypeError(f"no TOML for {value!r}")


def rates(times: dict[int, float], before: int, during: int, after: int) -> dict:
    """Ticks per second before the first request (its last three quarters: the first ticks warm
    up), during the requests and after the last (from the tick after it), from each tick's time
    (seconds) by tick; and the seconds of the first request tick (from the state before it)."""

    def rate(lo: int, hi: int) -> float | None:
        if lo not in times or hi not in times or hi <= lo or times[hi] <= times[lo]:
            return None
        return (hi - lo) / (times[hi] - times[lo])

    first, last, end = before, before + during - 1, before + during + after
    out = {
        "before": rate(before // 4, first - 1),
        "during": rate(first - 1, last) if during > 1 else None,
        "after": rate(last + 1, end),
        "first_request_tick_seconds": times[first] - times[first - 1] if first in times else None,
    }
    steady = [times[t] - times[t - 1] for t in range(before // 4 + 1, first) if t in times and t - 1 in times]
    out["tick_seconds_before_median"] = float(np.median(steady)) if steady else None
    for name in ("during", "after"):
        now, then = out[name], out["before"]
        out[f"{name}_over_before"] = now / then if now and then else None
    return out


def bus(scenario: Path, shape_: dict, agents: int, folder: Path) -> dict:
    """`tether run` on the scenario file; the tick times from its log (/world/state, log time)."""
    from tether.monitor.analysis.logfile import records
    from tether.monitor.log import tether_pb2 as pb
    from tether.monitor.log import world

    out, summary = folder / f"{scenario.stem}.mcap", folder / f"{scenario.stem}.json"
    cmd = [
        sys.executable, "-m", "tether", "run", str(scenario), "--agents", str(agents), "--out", str(out),
        "--summary", str(summary), "--quiet", "--deadline", "60",
    ]  # fmt: skip
    if shape_["robots"] >= DECIMATE_FROM:  # as `make bench` records the largest sizes
        cmd += ["--every", "10"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"tether run failed: {proc.stderr[-2000:]}")
    result = json.loads(summary.read_text())
    times = {
        pb.WorldState.FromString(m.data).tick: m.log_time / 1e9 for _, m in records(out, {world.STATE})
    }  # fmt: skip
    profile = result.get("profile", {}).get("world", {})
    return {
        "command": cmd[2:],
        **{k: result.get(k) for k in ("ticks", "phase", "joins", "leaves", "refusals", "robots_start", "robots_end")},
        **{k: result.get(k) for k in ("disconnected_ticks", "held_steps", "recorded_ticks_per_second")},
        "startup_seconds": result.get("startup_seconds"),
        "world_regroup_seconds": profile.get("regroup_seconds"),
        "world_cpu_seconds": profile.get("cpu_seconds"),
        "agents_cpu_seconds": sorted(
            a.get("cpu_seconds", 0.0) for a in result.get("profile", {}).get("agents", {}).values()
        ),  # (newcomers go to one agent: how uneven the agents' work became)
        **rates(times, shape_["before"], shape_["during"], shape_["after"]),
    }


SIM = """
import json, sys, time
import tether.blas
from tether.scenario import resolve
from tether.sim import simulate
s = resolve(sys.argv[1])
simulate(s, ticks=2)  # (loads the compiled kernels, as the command's first tick would)
times = {}
r = simulate(s, on_tick=lambda c: times.__setitem__(c.tick, time.perf_counter()))
summary = r.summary()
print(json.dumps({"times": times, **{k: summary[k] for k in ("ticks", "joins", "leaves", "refusals",
    "robots_start", "robots_end", "disconnected_ticks", "ticks_per_second")}}))
"""


def in_process(scenario: Path, shape_: dict) -> dict:
    """`tether.sim.simulate` on the scenario file in a fresh process; each tick's time."""
    proc = subprocess.run([sys.executable, "-c", SIM, str(scenario)], capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"sim failed: {proc.stderr[-2000:]}")
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    times = {int(k): v for k, v in result.pop("times").items()}
    return {**result, **rates(times, shape_["before"], shape_["during"], shape_["after"])}


def measure(row: str, quick: bool, agents: int, modes: list[str], log) -> dict:
    shape_ = shape(row, quick)
    started = time.perf_counter()
    data = plan(**shape_)
    out = {"row": row, **shape_, "plan_seconds": round(time.perf_counter() - started, 2)}
    with tempfile.TemporaryDirectory() as tmp:
        scenario = Path(tmp) / f"group-{row}.toml"
        scenario.write_text(toml(data))
        if "sim" in modes:
            out["sim"] = in_process(scenario, shape_)
            log(f"  {row} sim: {_shown(out['sim'])}")
        if "bus" in modes:
            out["bus"] = bus(scenario, shape_, agents, Path(tmp))
            log(f"  {row} bus: {_shown(out['bus'])}")
    return out


def _shown(r: dict) -> str:
    def f(v):
        return "–" if v is None else f"{v:.2f}"

    return (
        f"{r['joins']} joins, {r['leaves']} leaves, refused {r['refusals']}; ticks/s before {f(r['before'])}, "
        f"during {f(r['during'])}, after {f(r['after'])} (after ÷ before {f(r['after_over_before'])}); "
        f"first request tick {f(r['first_request_tick_seconds'])} s (median tick before "
        f"{f(r['tick_seconds_before_median'])} s)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="small swarms, few ticks (the unit test's)")
    parser.add_argument("--rows", default="churn,burst")
    parser.add_argument("--modes", default="sim,bus")
    parser.add_argument("--agents", type=int, default=2)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    log = lambda text: print(text, file=sys.stderr, flush=True)  # noqa: E731
    rows = []
    args.out.mkdir(parents=True, exist_ok=True)
    for row in args.rows.split(","):
        log(f"{row}:")
        rows.append(measure(row, args.quick, args.agents, args.modes.split(","), log))
        report = {"benchmark": "group", "date": time.strftime("%Y-%m-%d %H:%M:%S"), "quick": args.quick, "rows": rows}
        (args.out / "group.json").write_text(json.dumps(report, indent=1) + "\n")


if __name__ == "__main__":
    main()
