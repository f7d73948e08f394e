"""One measurement of each in-project variant at one size, in a fresh process: a real `tether run`
(recording everything, or with the lean log), the floor (in process, no bus, with λ2), `tether
sim` as the command runs it, and bench/work.py's work per tick. (The bare run, the ceiling and the
lean ceiling are bench/bare.py's, bench/ceiling.py's and bench/lean.py's.)"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from bench import scenario_args
from bench.rss import Sampler, growth
from bench.sizes import DECIMATE_FROM, every


def tether_run(robots: int, agents: int, ticks: int, recording: Sequence[str] = ()) -> dict:
    """`tether run` of the benched scenario (`recording`: its record options; none: everything,
    decimated from DECIMATE_FROM robots): its summary, with each process's CPU time over the
    ticks, peak RSS, the monitor's RSS growth per tick and lag, and the log's size."""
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
        launched = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        sampler = Sampler(proc.pid)
        _, err = proc.communicate(timeout=3600)
        command_seconds = time.perf_counter() - launched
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
        # issue 24's start-up: the whole command's wall time (its own start and end included) less its ticks
        result["wall_less_ticking_seconds"] = command_seconds - result["world_seconds"]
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


def last_json(cmd: list[str], what: str) -> dict:
    """The JSON of the last line `cmd` prints; RuntimeError with the end of its stderr if it fails."""
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"{what} failed: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def in_process(robots: int, what: str, code: str) -> dict:
    """`code` in a fresh interpreter, with `s` the benched scenario of `robots` robots and
    tether.sim's `simulate` at hand; it prints its result as one JSON line."""
    scenario = f"resolve({scenario_args(robots)[0]!r}" + (f", robots={robots})" if robots != 32 else ")")
    head = f"import json\nfrom tether.scenario import resolve\nfrom tether.sim import simulate\ns = {scenario}\n"
    return last_json([sys.executable, "-c", head + code], what)


def floor(robots: int, ticks: int) -> dict:
    """The model alone, in process, no bus, with λ2 as the monitor computes it."""
    code = (
        "from tether.connectivity import lambda2_every\nfrom tether.profile import peak_rss_mb\n"
        f"r = simulate(s, ticks={ticks}, lambda2=lambda2_every({robots}))\n"
        "print(json.dumps({'ticks': r.ticks, 'seconds': r.wall_seconds, 'ticks_per_second': r.ticks / r.wall_seconds,"
        " 'peak_rss_mb': peak_rss_mb()}))\n"
    )
    return in_process(robots, "floor", code)


def sim_run(robots: int, ticks: int) -> dict:
    """`tether sim` as the command runs it (no λ2), in a fresh process: the in-process floor users sweep with."""
    code = (
        "simulate(s, ticks=3)\n"  # (loads the compiled kernels, as the command's first tick would)
        f"r = simulate(s, ticks={ticks})\n"
        "print(json.dumps({'ticks': r.ticks, 'seconds': r.wall_seconds,"
        " 'ticks_per_second': r.ticks / r.wall_seconds}))\n"
    )
    return in_process(robots, "sim", code)


def work_run(robots: int, agents: int, ticks: int) -> dict:
    """bench/work.py in a fresh process: the work of `ticks` ticks, recorded as the tether run records."""
    cmd = [sys.executable, "-m", "bench.work", "--robots", str(robots), "--agents", str(agents)]
    return last_json(cmd + ["--ticks", str(ticks), "--every", str(every(robots))], "work")
