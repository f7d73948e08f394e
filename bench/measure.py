"""One size's row of `make bench`: every variant measured `repeats` times, interleaved, then their
medians, ratios, CPU and memory (bench/results/bench.json's `results`)."""

from __future__ import annotations

import statistics
from collections.abc import Callable

from bench import bare, ceiling, lean, work
from bench.runs import floor, sim_run, tether_run, work_run
from bench.sizes import DECIMATE_FROM, LEAN, OPTIONAL, RATE, SIM_TICKS, VARIANTS, ticks_for


def median_of(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def measure(robots: int, agents: int, repeats: int, quick: bool, log: Callable[[str], None]) -> dict:
    """One size's row: every variant `repeats` times, interleaved, and their medians and ratios."""
    ticks = ticks_for(robots, quick)
    runs: dict[str, list[dict]] = {name: [] for name in VARIANTS}
    for k in range(repeats):  # interleaved, so drift on a shared machine hits all of them alike
        runs["ceiling"].append(ceiling.run(robots, agents, ticks))
        if lean.available() and (measured := lean.run(robots, agents, ticks)) is not None:
            runs["lean_ceiling"].append(measured)
        runs["tether"].append(tether_run(robots, agents, ticks))
        if robots < DECIMATE_FROM:  # from there on, the default run already records lean
            runs["lean"].append(tether_run(robots, agents, ticks, LEAN))
        if robots < DECIMATE_FROM or k == 0:  # one bare run at the largest sizes (start-up takes minutes)
            runs["bare"].append(bare.run(robots, agents, ticks))
        runs["floor"].append(floor(robots, ticks))
        runs["sim"].append(sim_run(robots, SIM_TICKS.get(robots, ticks) if not quick else ticks))
        runs["work"].append(work_run(robots, agents, ticks))
        log(
            f"  N={robots} run {k + 1}/{repeats}: "
            + ", ".join(
                f"{name} {runs[name][-1][RATE.get(name, 'ticks_per_second')]:.1f}"
                for name in runs
                if name != "work" and runs[name]
            )
            + f" ticks/s, work {runs['work'][-1]['work_ms_per_tick']:.1f} ms/tick"
        )
    if not runs["lean"]:
        runs["lean"] = runs["tether"]
    rate = {name: median_of(runs[name], RATE.get(name, "ticks_per_second")) for name in runs if name not in OPTIONAL}
    lean_ceiling = median_of(runs["lean_ceiling"], "ticks_per_second") if runs["lean_ceiling"] else None
    growths = [g for r in runs["tether"] if (g := r["monitor_rss_growth_mb_per_tick"]) is not None]
    lags = [r["monitor_lag_max"] for r in runs["tether"] + runs["lean"] if r.get("monitor_lag_max") is not None]
    cpu = {name: median_of(runs[name], "cpu_ms_per_tick") for name in ("tether", "lean", "ceiling")}
    peaks: dict[str, float] = {}
    for r in runs["tether"] + runs["lean"]:
        for name, mb in r["peak_rss_mb"].items():
            kind = name.split(":")[0]
            peaks[kind] = max(peaks.get(kind, 0.0), mb)
    effort = {
        key: median_of(runs["work"], key)
        for key in ("work_ms_per_tick", "critical_ms_per_tick", "world_ms_per_tick", "agents_ms_per_tick")
    }
    effort["monitor"] = statistics.median(r["cpu_ms_per_tick"]["monitor"] for r in runs["work"])
    allowed = work.bounds(effort, {"ticks_per_second": rate["ceiling"], "cpu_ms_per_tick": cpu["ceiling"]})
    return {
        "robots": robots,
        "agents": agents,
        "ticks": ticks,
        "repeats": repeats,
        "work_ms_per_tick": effort,
        "bound": allowed,
        "tether_over_bound": rate["tether"] / rate["ceiling"] / allowed["bound"],
        "tether_ticks_per_second": rate["tether"],
        "lean_ticks_per_second": rate["lean"],
        "tether_world_ticks_per_second": median_of(runs["tether"], "ticks_per_second"),
        "ceiling_ticks_per_second": rate["ceiling"],
        "floor_ticks_per_second": rate["floor"],
        "bare_ticks_per_second": rate["bare"],
        "bare_runs": len(runs["bare"]),
        "tether_over_ceiling": rate["tether"] / rate["ceiling"],
        "lean_ceiling_ticks_per_second": lean_ceiling,
        "sim_ticks_per_second": rate["sim"],
        "tether_over_lean_ceiling": rate["tether"] / lean_ceiling if lean_ceiling else None,
        "sim_over_lean_ceiling": rate["sim"] / lean_ceiling if lean_ceiling else None,
        "monitor_rss_growth_mb_per_tick": statistics.median(growths) if growths else None,
        "monitor_lag_max": max(lags) if lags else None,
        "monitor_wait_ms_per_tick": median_of(runs["tether"], "monitor_wait_ms_per_tick"),
        "lean_over_ceiling": rate["lean"] / rate["ceiling"],
        "bare_over_ceiling": rate["bare"] / rate["ceiling"],
        "tether_over_floor": rate["tether"] / rate["floor"],
        "tether_us_per_robot_tick": 1e6 / (rate["tether"] * robots),
        "startup_seconds": median_of(runs["tether"], "startup_seconds"),
        "wall_less_ticking_seconds": median_of(runs["tether"], "wall_less_ticking_seconds"),
        "recorded_ticks_per_second": median_of(runs["tether"], "recorded_ticks_per_second"),
        "cpu_ms_per_tick": cpu,
        "cpu_us_per_robot_tick": {k: 1e3 * v / robots for k, v in cpu.items()},
        "complete": all(r["complete"] for r in runs["tether"] + runs["lean"] + runs["bare"]),
        "mcap_bytes_per_tick": median_of(runs["tether"], "mcap_bytes_per_tick"),
        "lean_mcap_bytes_per_tick": median_of(runs["lean"], "mcap_bytes_per_tick"),
        "peak_rss_mb": peaks,
        "breakdown_ms_per_tick": breakdown(runs["tether"]),
        "cpu_breakdown_ms_per_tick": {
            kind: round(statistics.median(1e3 * r["cpu_seconds"][kind] / r["ticks"] for r in runs["tether"]), 3)
            for kind in ("world", "agents", "monitor", "monitor_helpers")
        },
        "runs": runs,
    }


def stages(profile: dict):
    """(stage, seconds) of a process's profile: its `<stage>_seconds` timers, CPU time aside."""
    return [(k[: -len("_seconds")], v) for k, v in profile.items() if k.endswith("_seconds") and k != "cpu_seconds"]


def breakdown(runs: list[dict]) -> dict:
    """Median per-tick milliseconds of each stage: the world's sensing, encoding, publishing,
    waiting and applying; the agents' decoding, steering and publishing (summed over agents)."""
    rows = []
    for r in runs:
        ticks = max(1, r["ticks"])
        world = r.get("profile", {}).get("world", {})
        row = {f"world_{name}": 1e3 * v / ticks for name, v in stages(world)}
        for profile in r.get("profile", {}).get("agents", {}).values():
            for name, v in stages(profile):
                row[f"agents_{name}"] = row.get(f"agents_{name}", 0.0) + 1e3 * v / ticks
        rows.append(row)
    names = sorted({k for row in rows for k in row})
    return {k: round(statistics.median(row.get(k, 0.0) for row in rows), 3) for k in names}
