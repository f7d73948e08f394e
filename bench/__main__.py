"""`make bench`: for each swarm size, tether (a real `tether run`, recording everything), tether
with the lean log (LEAN), the bare run (world and agents alone, no monitor: bench/bare.py), the
ceiling (raw zenoh lockstep of the same pattern, with a monitor role: bench/ceiling.py), the lean
ceiling (the minimal lockstep outside the project, no monitor: bench/lean.py), the floor (in
process, no bus, with λ2) and `tether sim` (in process, as the command runs it), each in fresh
processes, medians of --repeats runs, with each process's CPU time over the ticks, its peak RSS,
the monitor's RSS growth per tick and how far behind the world it was. Writes
bench/results/bench.json and bench/results/bench.md.

    python -m bench [--sizes 32,256,1024,10000] [--repeats 3] [--agents 2] [--quick]"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path

import tether.blas  # noqa: F401 (first: OpenBLAS on one thread, as in every tether process)
from bench import bare, ceiling, lean, scenario_args, work
from bench.rss import Sampler, growth

RESULTS = Path(__file__).resolve().parent / "results"
TICKS = {32: 400, 256: 300, 1024: 300, 10000: 60}  # long enough that the first ticks do not weigh
TARGETS = {32: 0.6, 256: 0.5, 1024: 0.5, 10000: 0.5}  # tether ÷ ceiling targets (docs/performance.md)
DECIMATE_FROM = 5000  # from this size on, the per-robot mirror and /scene are recorded every 10th tick


SIM_TICKS = {32: 4633}  # `tether sim paper` runs the whole course


def ticks_for(robots: int, quick: bool) -> int:
    ticks = TICKS.get(robots, max(5, 30000 // robots))
    return max(3, ticks // 4) if quick else ticks


# A tether run's rate counts until the monitor has taken in the final status, not only until the
# world has finished: a monitor that falls behind would hold a longer run back (BLOCK congestion control)
RATE = {"tether": "recorded_ticks_per_second", "lean": "recorded_ticks_per_second"}
OPTIONAL = ("work", "lean_ceiling")  # runs without a rate, and the lean ceiling, which needs its own build
LEAN = ["--no-mirror", "--every", "10"]  # the lean log: no per-robot mirror, /scene every 10th tick


def tether_run(robots: int, agents: int, ticks: int, recording: Sequence[str] = ()) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out, summary = Path(tmp) / "bench.mcap", Path(tmp) / "bench.json"
        cmd = [
            sys.executable,
            "-m",
            "tether",
            "run",
            *scenario_args(robots),
            "--agents",
            str(agents),
            "--ticks",
            str(ticks),
            "--out",
            str(out),
            "--summary",
            str(summary),
            "--quiet",
            "--deadline",
            "60",
        ]
        if robots >= DECIMATE_FROM and not recording:
            cmd += ["--every", "10"]
        cmd += list(recording)
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        sampler = Sampler(proc.pid)
        _, err = proc.communicate(timeout=3600)
        peaks = sampler.stop()
        series = sampler.series
        if proc.returncode != 0:  # the logs go with the temporary directory: keep their ends
            tails = "".join(
                f"\n--- {log.name}\n" + log.read_text(errors="replace")[-1500:]
                for log in sorted((Path(tmp) / "bench.logs").glob("*.log"))
            )
            raise RuntimeError(f"tether run failed: {err[-2000:]}{tails}")
        result = json.loads(summary.read_text())
        result["command"] = cmd[2:]
        result["peak_rss_mb"] = peaks
        result["cpu_seconds"] = cpu_of(result.get("profile", {}))
        result["cpu_ms_per_tick"] = 1e3 * sum(result["cpu_seconds"].values()) / max(1, result["ticks"])
        complete = (
            result["phase"] == "done"
            and result["agents"] == agents
            and not result["held_steps"]
            and result["ticks"] == ticks
        )
        result["complete"] = complete
        result["startup_seconds"] = result.get("startup_seconds") or result["wall_seconds"] - result["world_seconds"]
        first, seconds = result["startup_seconds"], result["world_seconds"]  # the world's ticks, since launch
        result["monitor_rss_growth_mb_per_tick"] = growth(
            series, first + 0.25 * seconds, first + seconds, result.get("ticks_per_second") or 0.0
        )  # after a quarter of the run (warm-up: the log's first chunks, the first states)
        world = result.get("profile", {}).get("world", {})
        result["monitor_lag_max"] = world.get("monitor_lag_max")
        result["monitor_wait_ms_per_tick"] = 1e3 * world.get("monitors_seconds", 0.0) / max(1, result["ticks"])
        if not complete:
            print(
                f"warning: incomplete run (phase {result['phase']}, {result['agents']} agents, "
                f"{result['held_steps']} held steps): {err[-500:]}",
                file=sys.stderr,
            )
        result["mcap_bytes"] = out.stat().st_size
        result["mcap_bytes_per_tick"] = out.stat().st_size / max(1, result["ticks"])
        return result


def cpu_of(profile: dict) -> dict:
    """CPU seconds of each kind of process over the run's ticks (start-up excluded), from the
    processes' own reports: world, agents (summed), monitor loop, monitor helpers."""
    monitor = profile.get("monitor", {})
    return {
        "world": profile.get("world", {}).get("cpu_seconds", 0.0),
        "agents": sum(a.get("cpu_seconds", 0.0) for a in profile.get("agents", {}).values()),
        "monitor": monitor.get("cpu_seconds", 0.0),
        "monitor_helpers": monitor.get("workers_cpu_seconds", 0.0),
    }


def floor(robots: int, ticks: int) -> dict:
    code = (
        "import json, sys, time\nfrom tether.scenario import resolve\nfrom tether.sim import simulate\n"
        "from tether.connectivity import lambda2_every\n"
        "from tether.profile import peak_rss_mb\n"
        f"s = resolve({scenario_args(robots)[0]!r}" + (f", robots={robots})" if robots != 32 else ")") + "\n"
        f"r = simulate(s, ticks={ticks}, lambda2=lambda2_every({robots}))\n"
        "print(json.dumps({'ticks': r.ticks, 'seconds': r.wall_seconds, 'ticks_per_second': r.ticks / r.wall_seconds,"
        " 'peak_rss_mb': peak_rss_mb()}))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"floor failed: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def sim_run(robots: int, ticks: int) -> dict:
    """`tether sim` as the command runs it (no λ2), in a fresh process: the in-process floor users sweep with."""
    code = (
        "import json\nfrom tether.scenario import resolve\nfrom tether.sim import simulate\n"
        f"s = resolve({scenario_args(robots)[0]!r}" + (f", robots={robots})" if robots != 32 else ")") + "\n"
        "simulate(s, ticks=3)\n"  # (loads the compiled kernels, as the command's first tick would)
        f"r = simulate(s, ticks={ticks})\n"
        "print(json.dumps({'ticks': r.ticks, 'seconds': r.wall_seconds,"
        " 'ticks_per_second': r.ticks / r.wall_seconds}))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"sim failed: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def work_run(robots: int, agents: int, ticks: int) -> dict:
    """bench/work.py in a fresh process: the work of `ticks` ticks, recorded as the tether run records."""
    every = 10 if robots >= DECIMATE_FROM else 1
    cmd = [
        sys.executable,
        "-m",
        "bench.work",
        "--robots",
        str(robots),
        "--agents",
        str(agents),
        "--ticks",
        str(ticks),
        "--every",
        str(every),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"work failed: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def machine() -> dict:
    cpu = next(
        (
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        ),
        platform.processor(),
    )
    return {
        "cpus": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "eclipse-zenoh": metadata.version("eclipse-zenoh"),
        "numpy": metadata.version("numpy"),
        "tether": metadata.version("tether"),
        "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def median_of(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def measure(robots: int, agents: int, repeats: int, quick: bool, log) -> dict:
    ticks = ticks_for(robots, quick)
    runs: dict[str, list[dict]] = {
        "tether": [], "lean": [], "bare": [], "ceiling": [], "lean_ceiling": [], "floor": [], "sim": [], "work": []
    }  # fmt: skip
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


def _value(value, digits: int = 2) -> str:
    return "–" if value is None or value != value else f"{value:.{digits}f}"


def table(rows: list[dict]) -> str:
    lines = [
        "The issue's rows (issue 24; same-run ratios, medians): tether ÷ the lean ceiling (no monitor, "
        "../shared/bench/ceiling), `tether sim` ÷ the lean ceiling, the monitor's RSS growth per tick after "
        "a quarter of the run, the ticks recorded per second, start-up (launch to the world's first tick), and "
        "the monitor's lag (the most ticks it was behind a tick's start; the world waits at --monitor-lag):",
        "",
        "| N | tether ticks/s | lean ceiling ticks/s | tether ÷ lean ceiling | sim ticks/s | sim ÷ lean ceiling | "
        "monitor RSS MB/tick | recorded ticks/s | start-up s | monitor lag max | world waits for it, ms/tick |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robots']} | {r['tether_ticks_per_second']:.1f} | {_value(r['lean_ceiling_ticks_per_second'], 1)} | "
            f"{_value(r['tether_over_lean_ceiling'])} | {_value(r['sim_ticks_per_second'], 1)} | "
            f"{_value(r['sim_over_lean_ceiling'])} | {_value(r['monitor_rss_growth_mb_per_tick'], 3)} | "
            f"{r['tether_ticks_per_second']:.1f} | {r['startup_seconds']:.1f} | "
            f"{'–' if r['monitor_lag_max'] is None else r['monitor_lag_max']} | {r['monitor_wait_ms_per_tick']:.2f} |"
        )
    lines += [
        "",
        "| N | ticks | tether ticks/s | tether's world alone | lean-log ticks/s | bare ticks/s | ceiling ticks/s | "
        "floor ticks/s | tether ÷ ceiling | lean ÷ ceiling | bare ÷ ceiling | tether ÷ floor | µs per robot-tick | "
        "start-up s | complete |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robots']} | {r['ticks']} | {r['tether_ticks_per_second']:.1f} | "
            f"{r['tether_world_ticks_per_second']:.1f} | {r['lean_ticks_per_second']:.1f} | "
            f"{r['bare_ticks_per_second']:.1f}{'' if r['bare_runs'] == r['repeats'] else ' (1 run)'} | "
            f"{r['ceiling_ticks_per_second']:.1f} | {r['floor_ticks_per_second']:.1f} | "
            f"{r['tether_over_ceiling']:.2f} | {r['lean_over_ceiling']:.2f} | {r['bare_over_ceiling']:.2f} | "
            f"{r['tether_over_floor']:.2f} | "
            f"{r['tether_us_per_robot_tick']:.1f} | {r['startup_seconds']:.0f} | {'yes' if r['complete'] else 'NO'} |"
        )
    lines += [
        "",
        "CPU time over the ticks, all processes summed (start-up excluded), and where tether's goes "
        "(ms per tick, medians):",
        "",
        "| N | tether | lean log | ceiling | tether ÷ ceiling | µs per robot-tick (tether / ceiling) | "
        "world | agents | monitor loop | monitor helpers |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        c, u, b = r["cpu_ms_per_tick"], r["cpu_us_per_robot_tick"], r["cpu_breakdown_ms_per_tick"]
        lines.append(
            f"| {r['robots']} | {c['tether']:.2f} | {c['lean']:.2f} | {c['ceiling']:.2f} | "
            f"{c['tether'] / c['ceiling']:.1f} | {u['tether']:.1f} / {u['ceiling']:.1f} | {b['world']:.2f} | "
            f"{b['agents']:.2f} | {b['monitor']:.2f} | {b['monitor_helpers']:.2f} |"
        )
    lines += [
        "",
        "What the design allows: tether's own work per tick in one process with no bus (bench/work.py, ms "
        "of CPU, medians), and the most tether ÷ ceiling it leaves (by time: the ceiling's tick plus the critical "
        "path, the world's sensing, encoding and stepping and the slowest agent's decoding and steering; by CPU: "
        "the ceiling's CPU plus all the work, on "
        f"{os.cpu_count()} cores):",
        "",
        "| N | work: world | agents | monitor | all | critical path | ceiling: tick ms | CPU ms | bound by time | "
        "bound by CPU | tether ÷ ceiling | target | tether ÷ bound |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        w, b, target = r["work_ms_per_tick"], r["bound"], TARGETS.get(r["robots"])
        lines.append(
            f"| {r['robots']} | {w['world_ms_per_tick']:.2f} | {w['agents_ms_per_tick']:.2f} | {w['monitor']:.2f} | "
            f"{w['work_ms_per_tick']:.2f} | {w['critical_ms_per_tick']:.2f} | "
            f"{1e3 / r['ceiling_ticks_per_second']:.2f} | {r['cpu_ms_per_tick']['ceiling']:.2f} | "
            f"{b['by_time']:.2f} | {b['by_cpu']:.2f} | {r['tether_over_ceiling']:.2f} | "
            f"{'' if target is None else f'{target:.1f}'} | {r['tether_over_bound']:.2f} |"
        )
    lines += [
        "",
        "Peak RSS (MB) and log size:",
        "",
        "| N | world | agent | monitor | monitor helper | MCAP bytes/tick | lean-log bytes/tick |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = r["peak_rss_mb"]
        lines.append(
            f"| {r['robots']} | "
            + " | ".join(f"{p.get(k, 0):.0f}" for k in ("world", "agent", "monitor", "monitor-worker"))
            + f" | {r['mcap_bytes_per_tick']:.0f} | {r['lean_mcap_bytes_per_tick']:.0f} |"
        )
    lines += ["", "Wall time per stage (ms per tick, medians; agents summed over processes):", ""]
    names = sorted({k for r in rows for k in r["breakdown_ms_per_tick"]})
    lines.append("| N | " + " | ".join(names) + " |")
    lines.append("|---|" + "---|" * len(names))
    for r in rows:
        lines.append(
            f"| {r['robots']} | " + " | ".join(f"{r['breakdown_ms_per_tick'].get(k, 0):.2f}" for k in names) + " |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", default="32,256,1024,10000")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--agents", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="fewer ticks per run")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    log = lambda text: print(text, file=sys.stderr, flush=True)  # noqa: E731
    rows: list[dict] = []
    args.out.mkdir(parents=True, exist_ok=True)
    for robots in (int(n) for n in args.sizes.split(",")):
        log(f"N = {robots}")
        rows.append(measure(robots, args.agents, args.repeats, args.quick, log))
        # after each size, so that a size that fails leaves the others' results
        (args.out / "bench.json").write_text(json.dumps({"machine": machine(), "results": rows}, indent=1) + "\n")
        (args.out / "bench.md").write_text(table(rows) + "\n")
    print(table(rows))


if __name__ == "__main__":
    main()
