"""A monitor slower than the world (throttled on purpose) holds the run back by the world's lag
at most: it records every tick and its memory stays bounded (docs/protocol.md, "Tick semantics")."""

import json
import os
import time

import pytest
from conftest import reap
from conftest import spawn as start

from tether.launch import free_port

pytestmark = pytest.mark.process

TICKS, LAG, THROTTLE = 300, 4, 0.01  # the monitor records at most 100 ticks/s, the world alone runs faster


def rss_mb(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/status") as f:
            return next(int(line.split()[1]) / 1024 for line in f if line.startswith("VmRSS:"))
    except (OSError, StopIteration):
        return None


def test_a_slow_monitor_records_every_tick_with_bounded_memory(tmp_path):
    run, world_at = "lag1", f"tcp/127.0.0.1:{free_port()}"
    out, summary, told = tmp_path / "lag.mcap", tmp_path / "lag.json", tmp_path / "world.json"
    world = start(
        "world", "paper", "--ticks", TICKS, "--run", run, "--listen", world_at, "--monitors", 1,
        "--monitor-lag", LAG, "--deadline", 30, "--summary", told, log=tmp_path / "world.log",
    )  # fmt: skip
    monitor = start(
        "monitor", "--run", run, "--connect", world_at, "--out", out, "--summary", summary, "--no-mirror",
        log=tmp_path / "monitor.log", env={**os.environ, "TETHER_MONITOR_THROTTLE": str(THROTTLE)},
    )  # fmt: skip
    agent = start("agent", "--run", run, "--connect", world_at, log=tmp_path / "agent.log")
    samples, started, log = [], None, tmp_path / "world.log"
    try:
        until = time.monotonic() + 120
        while monitor.poll() is None and time.monotonic() < until:
            if started is None and "starting" in log.read_text():
                started = time.monotonic()  # tick 0: the monitor's start-up (imports, kernels) is over
            if started is not None and time.monotonic() > started + 0.5 and (mb := rss_mb(monitor.pid)) is not None:
                samples.append(mb)
            time.sleep(0.05)
        assert monitor.wait(30) == 0, (tmp_path / "monitor.log").read_text()[-2000:]
        assert world.wait(30) == 0
    finally:
        reap(world, monitor, agent)
    result, status = json.loads(summary.read_text()), json.loads(told.read_text())
    assert result["phase"] == "done" and result["first_tick"] == 0
    assert result["states_recorded"] == TICKS + 1 and result["unaudited"] == 0  # every tick
    assert result["audited"] == 32 * TICKS
    assert 0 <= status["profile"]["monitor_lag_max"] <= LAG  # the most ticks it was behind a tick's start
    # the world ended at most LAG ticks ahead of the monitor (with no lag: 0.9 s against 3.9 s here)
    assert result["monitor_seconds"] - result["world_seconds"] < (LAG + 2) * THROTTLE + 1.0, result
    per_tick = 2 * 32 + 8  # a tick's traffic: readings, commands, a state, a status, ...
    assert result["profile"]["monitor"]["backlog_max"] <= (LAG + 3) * per_tick
    steady = samples[:-5]  # (not its last words: the summary, the log's index)
    assert max(steady) - min(steady) < 10.0, steady  # flat: +4 MB here; with no lag, +22 MB over the run
