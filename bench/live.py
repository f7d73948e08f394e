"""The live view's cost, and what a viewer that reads nothing costs the run: `tether run` on the
paper's scenario without a live view, with one and no viewer, and with one and a viewer that
subscribes to every channel and never reads (a frozen tab). Interleaved, `--repeats` each; the
recorded rate of each. Writes bench/results/live.json.

    python -m bench.live [--ticks 1500] [--repeats 3]"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
sys.path.insert(0, str(ROOT / "tests" / "system"))  # the plain Foxglove WebSocket client of the tests

from foxglove_ws import Client, Stalled  # noqa: E402

from tether.launch import free_port  # noqa: E402

LIVE = {"/scene", "/monitor/connectivity", "/monitor/events", "/monitor/violations", "/world/state"}


def once(variant: str, ticks: int, folder: Path) -> float:
    """The recorded ticks per second of one run."""
    port, out = free_port(), folder / f"{variant}-{time.monotonic_ns()}.mcap"
    args = [sys.executable, "-m", "tether", "run", "paper", "--ticks", str(ticks), "--out", str(out), "--quiet"]
    if variant != "none":
        args += ["--live", str(port)]
    run = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    stalled = None
    if variant == "stalled":
        viewer = Client.when_up(f"ws://127.0.0.1:{port}")
        ids = [c["id"] for c in viewer.wait_channels(LIVE).values()]
        viewer.close()
        stalled = Stalled("127.0.0.1", port, ids)
    _, err = run.communicate(timeout=600)
    if stalled is not None:
        stalled.close()
    if run.returncode != 0:
        raise SystemExit(f"{variant}: tether run failed:\n{err[-2000:]}")
    return json.loads(out.with_suffix(".json").read_text())["recorded_ticks_per_second"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--ticks", type=int, default=1500)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rates: dict[str, list[float]] = {"none": [], "live": [], "stalled": []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            for variant in rates:
                rates[variant].append(once(variant, args.ticks, Path(tmp)))
                print(f"{variant:>8}: {rates[variant][-1]:.1f} ticks/s", flush=True)
    median = {variant: statistics.median(values) for variant, values in rates.items()}
    report = {
        "benchmark": "live",
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "ticks": args.ticks,
        "repeats": args.repeats,
        "recorded_ticks_per_second": rates,
        "median": median,
        "live_over_none": round(median["live"] / median["none"], 3),
        "stalled_over_none": round(median["stalled"] / median["none"], 3),
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "live.json").write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps({k: report[k] for k in ("median", "live_over_none", "stalled_over_none")}))


if __name__ == "__main__":
    main()
