"""`make bench`'s results: the machine they were measured on, bench/results/bench.json (the
machine and every size's row) and bench/results/bench.md (the tables docs/performance.md shows)."""

from __future__ import annotations

import json
import os
import platform
import time
from importlib import metadata
from pathlib import Path

from bench.sizes import TARGETS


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


def _value(value, digits: int = 2) -> str:
    return "–" if value is None or value != value else f"{value:.{digits}f}"


def table(rows: list[dict]) -> str:
    lines = [
        "The issue's rows (issue 24; same-run ratios, medians): tether ÷ the lean ceiling (no monitor, "
        "../shared/bench/ceiling), `tether sim` ÷ the lean ceiling, the monitor's RSS growth per tick after "
        "a quarter of the run, the ticks recorded per second, start-up (the issue's: the command's wall time less "
        "its ticking time; and from the launch of the processes to the world's first tick), and "
        "the monitor's lag (the most ticks it was behind a tick's start; the world waits at --monitor-lag):",
        "",
        "| N | tether ticks/s | lean ceiling ticks/s | tether ÷ lean ceiling | sim ticks/s | sim ÷ lean ceiling | "
        "monitor RSS MB/tick | recorded ticks/s | start-up s (wall less ticking) | launch to tick 0, s | "
        "monitor lag max | world waits for it, ms/tick |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robots']} | {r['tether_ticks_per_second']:.1f} | {_value(r['lean_ceiling_ticks_per_second'], 1)} | "
            f"{_value(r['tether_over_lean_ceiling'])} | {_value(r['sim_ticks_per_second'], 1)} | "
            f"{_value(r['sim_over_lean_ceiling'])} | {_value(r['monitor_rss_growth_mb_per_tick'], 3)} | "
            f"{r['recorded_ticks_per_second']:.1f} | {r['wall_less_ticking_seconds']:.1f} | "
            f"{r['startup_seconds']:.1f} | {'–' if r['monitor_lag_max'] is None else r['monitor_lag_max']} | "
            f"{r['monitor_wait_ms_per_tick']:.2f} |"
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


def write(out: Path, rows: list[dict]) -> None:
    """bench.json and bench.md in `out`, of the rows so far."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps({"machine": machine(), "results": rows}, indent=1) + "\n")
    (out / "bench.md").write_text(table(rows) + "\n")
