"""Faults with real processes: a killed agent's robots hold still and the run goes on."""

import json
import signal

import numpy as np
import pytest
from conftest import Run, at_tick, positions, processes_of

pytestmark = pytest.mark.process


def test_killing_an_agent_mid_run_holds_its_robots_and_keeps_connectivity(tmp_path):
    run, out, summary = "kill1", tmp_path / "kill.mcap", tmp_path / "kill.json"
    with Run(tmp_path, run) as r:
        world = r.world("paper", "--bound", "strict", "--ticks", 400, "--monitors", 1, "--deadline", 0.5, progress=True)
        monitor = r.monitor("--out", out, "--summary", summary)
        agents = r.agents("0-15", "16-31")
        killed_at = at_tick(world, 60)
        agents[1].send_signal(signal.SIGKILL)
        assert world.wait(120) == 0, r.log("world")
        assert monitor.wait(60) == 0, r.log("monitor")
        assert agents[0].wait(30) == 0, r.log("agent0")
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
    run = "orphan1"
    with Run(tmp_path, run) as r:
        world = r.world("paper", "--ticks", 100000, "--monitors", 1, progress=True)
        agent = r.agent(None, "--orphan-timeout", 1.0)
        monitor = r.monitor("--out", tmp_path / "o.mcap", "--summary", tmp_path / "o.json", "--orphan-timeout", 1.0)
        at_tick(world, 20)
        world.send_signal(signal.SIGKILL)
        world.wait(10)
        assert agent.wait(30) == 0, r.log("agent0")
        assert monitor.wait(30) == 3, r.log("monitor")  # it recorded an incomplete run, and says so
    assert processes_of(run) == []
    result = json.loads((tmp_path / "o.json").read_text())
    assert result["phase"] == "incomplete" and result["states_recorded"] >= 20
