"""`make bench`: for each swarm size, tether (a real `tether run`), the ceiling (raw zenoh
lockstep of the same pattern) and the floor (in process, no bus), each in fresh processes,
medians of --repeats runs. Writes bench/results/bench.json and bench/results/bench.md.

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
from importlib import metadata
from pathlib import Path

from bench import ceiling
from bench.rss import Sampler

RESULTS = Path(__file__).resolve().parent / "results"
TICKS = {32: 400, 256: 100, 1024: 30, 10000: 6}
DECIMATE_FROM = 5000  # from this size on, the per-robot mirror and /scene are recorded every 10th tick


def scenario_args(robots: int) -> list[str]:
    return ["paper"] if robots == 32 else ["large", "--robots", str(robots)]


def ticks_for(robots: int, quick: bool) -> int:
    ticks = TICKS.get(robots, max(5, 30000 // robots))
    return max(3, ticks // 4) if quick else ticks


def tether_run(robots: int, agents: int, ticks: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out, summary = Path(tmp) / "bench.mcap", Path(tmp) / "bench.json"
        cmd = [sys.executable, "-m", "tether", "run", *scenario_args(robots), "--agents", str(agents), "--ticks",
               str(ticks), "--out", str(out), "--summary", str(summary), "--quiet", "--deadline", "30"]
        if robots >= DECIMATE_FROM:
            cmd += ["--every", "10"]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        sampler = Sampler(proc.pid)
        _, err = proc.communicate(timeout=3600)
        peaks = sampler.stop()
        if proc.returncode != 0:
            raise RuntimeError(f"tether run failed: {err[-2000:]}")
        result = json.loads(summary.read_text())
        result["peak_rss_mb"] = peaks
        result["mcap_bytes"] = out.stat().st_size
        result["mcap_bytes_per_tick"] = out.stat().st_size / max(1, result["ticks"])
        return result


def floor(robots: int, ticks: int) -> dict:
    code = ("import json, sys, time\nfrom tether.scenario import resolve\nfrom tether.sim import simulate\n"
            "from tether.profile import peak_rss_mb\n"
            f"s = resolve({scenario_args(robots)[0]!r}" + (f", robots={robots})" if robots != 32 else ")") + "\n"
            f"r = simulate(s, ticks={ticks}, lambda2=True)\n"
            "print(json.dumps({'ticks': r.ticks, 'seconds': r.wall_seconds, 'ticks_per_second': r.ticks / r.wall_seconds,"
            " 'peak_rss_mb': peak_rss_mb()}))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"floor failed: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def machine() -> dict:
    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor())
    return {"cpus": os.cpu_count(), "cpu": cpu, "python": platform.python_version(), "platform": platform.platform(),
            "eclipse-zenoh": metadata.version("eclipse-zenoh"), "numpy": metadata.version("numpy"),
            "tether": metadata.version("tether"), "date": time.strftime("%Y-%m-%d %H:%M:%S")}


def median_of(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def measure(robots: int, agents: int, repeats: int, quick: bool, log) -> dict:
    ticks = ticks_for(robots, quick)
    runs = {"tether": [], "ceiling": [], "floor": []}
    for k in range(repeats):  # interleaved, so drift on a shared machine hits all three alike
        runs["ceiling"].append(ceiling.run(robots, agents, ticks))
        runs["tether"].append(tether_run(robots, agents, ticks))
        runs["floor"].append(floor(robots, ticks))
        log(f"  N={robots} run {k + 1}/{repeats}: tether {runs['tether'][-1]['ticks_per_second']:.1f}, "
            f"ceiling {runs['ceiling'][-1]['ticks_per_second']:.1f}, floor {runs['floor'][-1]['ticks_per_second']:.1f} ticks/s")
    t, c, f = (median_of(runs[name], "ticks_per_second") for name in ("tether", "ceiling", "floor"))
    peaks: dict[str, float] = {}
    for r in runs["tether"]:
        for name, mb in r["peak_rss_mb"].items():
            kind = name.split(":")[0]
            peaks[kind] = max(peaks.get(kind, 0.0), mb)
    stages = breakdown(runs["tether"])
    return {"robots": robots, "agents": agents, "ticks": ticks, "repeats": repeats,
            "tether_ticks_per_second": t, "ceiling_ticks_per_second": c, "floor_ticks_per_second": f,
            "tether_over_ceiling": t / c, "tether_over_floor": t / f,
            "tether_us_per_robot_tick": 1e6 / (t * robots),
            "mcap_bytes_per_tick": median_of(runs["tether"], "mcap_bytes_per_tick"),
            "peak_rss_mb": peaks, "breakdown_ms_per_tick": stages, "runs": runs}


def breakdown(runs: list[dict]) -> dict:
    """Median per-tick milliseconds of each stage: the world's sensing, publishing, waiting and
    applying; the agents' decoding, steering and publishing (summed over agent processes)."""
    rows = []
    for r in runs:
        ticks = max(1, r["ticks"])
        world = r.get("profile", {}).get("world", {})
        row = {f"world_{k[:-8]}": 1e3 * v / ticks for k, v in world.items() if k.endswith("_seconds")}
        for profile in r.get("profile", {}).get("agents", {}).values():
            for k, v in profile.items():
                if k.endswith("_seconds"):
                    row[f"agents_{k[:-8]}"] = row.get(f"agents_{k[:-8]}", 0.0) + 1e3 * v / ticks
        rows.append(row)
    names = sorted({k for row in rows for k in row})
    return {k: round(statistics.median(row.get(k, 0.0) for row in rows), 3) for k in names}


def table(rows: list[dict]) -> str:
    lines = ["| N | ticks | tether ticks/s | ceiling ticks/s | floor ticks/s | tether ÷ ceiling | tether ÷ floor | µs per robot-tick | MCAP bytes/tick | peak RSS MB (world / agent / monitor / monitor worker) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        p = r["peak_rss_mb"]
        rss = " / ".join(f"{p.get(k, 0):.0f}" for k in ("world", "agent", "monitor", "monitor-worker"))
        lines.append(f"| {r['robots']} | {r['ticks']} | {r['tether_ticks_per_second']:.1f} | {r['ceiling_ticks_per_second']:.1f} | "
                     f"{r['floor_ticks_per_second']:.1f} | {r['tether_over_ceiling']:.2f} | {r['tether_over_floor']:.2f} | "
                     f"{r['tether_us_per_robot_tick']:.1f} | {r['mcap_bytes_per_tick']:.0f} | {rss} |")
    lines += ["", "Per-tick breakdown (ms, medians):", ""]
    names = sorted({k for r in rows for k in r["breakdown_ms_per_tick"]})
    lines.append("| N | " + " | ".join(names) + " |")
    lines.append("|---|" + "---|" * len(names))
    for r in rows:
        lines.append(f"| {r['robots']} | " + " | ".join(f"{r['breakdown_ms_per_tick'].get(k, 0):.2f}" for k in names) + " |")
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
    rows = []
    for robots in (int(n) for n in args.sizes.split(",")):
        log(f"N = {robots}")
        rows.append(measure(robots, args.agents, args.repeats, args.quick, log))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench.json").write_text(json.dumps({"machine": machine(), "results": rows}, indent=1) + "\n")
    (args.out / "bench.md").write_text(table(rows) + "\n")
    print(table(rows))


if __name__ == "__main__":
    main()
