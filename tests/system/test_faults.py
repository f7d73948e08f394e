"""Faults with real processes: a killed agent's robots hold still and the run goes on."""

import json
import signal
import subprocess

import numpy as np
import pytest
from conftest import positions, processes_of
from conftest import spawn as start

from tether.launch import free_port

pytestmark = pytest.mark.process


def test_killing_an_agent_mid_run_holds_its_robots_and_keeps_connectivity(tmp_path):
    run, world_at, monitor_at = "kill1", f"tcp/127.0.0.1:{free_port()}", f"tcp/127.0.0.1:{free_port()}"
    out, summary = tmp_path / "kill.mcap", tmp_path / "kill.json"
    world = start(
        "world",
        "paper",
        "--bound",
        "strict",
        "--ticks",
        400,
        "--run",
        run,
        "--listen",
        world_at,
        "--monitors",
        1,
        "--deadline",
        0.5,
        "--progress",
        stdout=subprocess.PIPE,
        text=True,
    )
    monitor = start(
        "monitor",
        "--run",
        run,
        "--listen",
        monitor_at,
        "--connect",
        world_at,
        "--out",
        out,
        "--summary",
        summary,
        stdout=subprocess.DEVNULL,
    )
    agents = [
        start(
            "agent",
            "--run",
            run,
            "--robots",
            spec,
            "--listen",
            "tcp/127.0.0.1:0",
            "--connect",
            world_at,
            "--connect",
            monitor_at,
            stdout=subprocess.DEVNULL,
        )
        for spec in ("0-15", "16-31")
    ]
    try:
        killed_at = None
        for line in world.stdout:
            tick = int(line.split()[1])
            if tick >= 60 and killed_at is None:
                agents[1].send_signal(signal.SIGKILL)
                killed_at = tick
        assert world.wait(120) == 0
        assert monitor.wait(60) == 0
        assert agents[0].wait(30) == 0
    finally:
        for p in (world, monitor, *agents):
            if p.poll() is None:
                p.kill()
                p.wait()
    assert killed_at is not None and killed_at < 300
    result = json.loads(summary.read_text())
    assert result["phase"] == "done" and result["ticks"] == 400
    assert result["disconnected_ticks"] == 0 and result["link_breaks"] == 0
    logged, ticks = positions(out)
    assert ticks == list(range(401))
    # within a few ticks of the kill the world sees the claims vanish; from then on they hold still
    settled = killed_at + 20
    held = logged[settled:, 16:32]
    assert np.array_equal(held, np.broadcast_to(held[0], held.shape))
    assert result["held_steps"] >= 16 * (400 - settled)
    # the surviving agent's robots kept moving
    assert np.abs(logged[-1, :16] - logged[settled, :16]).max() > 0.05
    assert processes_of(run) == []


def test_agent_and_monitor_leave_when_their_world_dies(tmp_path):
    run, world_at = "orphan1", f"tcp/127.0.0.1:{free_port()}"
    world = start(
        "world",
        "paper",
        "--ticks",
        100000,
        "--run",
        run,
        "--listen",
        world_at,
        "--progress",
        "--monitors",
        1,
        stdout=subprocess.PIPE,
        text=True,
    )
    agent = start(
        "agent",
        "--run",
        run,
        "--listen",
        "tcp/127.0.0.1:0",
        "--connect",
        world_at,
        "--orphan-timeout",
        1.0,
        stdout=subprocess.DEVNULL,
    )
    monitor = start(
        "monitor",
        "--run",
        run,
        "--listen",
        "tcp/127.0.0.1:0",
        "--connect",
        world_at,
        "--out",
        tmp_path / "o.mcap",
        "--summary",
        tmp_path / "o.json",
        "--orphan-timeout",
        1.0,
        stdout=subprocess.DEVNULL,
    )
    try:
        for line in world.stdout:
            if int(line.split()[1]) >= 20:
                break
        world.send_signal(signal.SIGKILL)
        world.wait(10)
        assert agent.wait(30) == 0
        assert monitor.wait(30) == 3  # it recorded an incomplete run, and says so
    finally:
        for p in (world, agent, monitor):
            if p.poll() is None:
                p.kill()
                p.wait()
    assert processes_of(run) == []
    result = json.loads((tmp_path / "o.json").read_text())
    assert result["phase"] == "incomplete" and result["states_recorded"] >= 20
