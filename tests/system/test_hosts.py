"""A run over several hosts: network namespaces on a bridge, each part of the run on its own host,
all of them zenoh clients of a `tether router` (a Python session, no zenohd). Needs root."""

import json

import numpy as np
import pytest
from conftest import positions
from hosts import wait_for

from tether.scenario import resolve
from tether.sim import simulate

# slow tier (make reliability): tests/system/test_deploy.py's open profile is the same layout (the
# router on host 0, the world and the monitor on host 1, the agents on host 2) in make test
pytestmark = [pytest.mark.network, pytest.mark.process, pytest.mark.slow]


def test_world_monitor_and_agents_on_other_hosts_through_a_router(hosts, tmp_path):
    router = f"tcp/{hosts.address(0)}:7447"
    client = ["--mode", "client", "--connect", router]
    with open(tmp_path / "hosts.log", "wb") as log:
        wait_for(tmp_path / "hosts.log", "listening", hosts.start(0, log, "router", "--listen", router))
        world = hosts.start(
            1,
            log,
            "world",
            "paper",
            "--ticks",
            60,
            "--run",
            "hosts",
            "--monitors",
            1,
            "--summary",
            tmp_path / "world.json",
            "--start-timeout",
            60,
            *client,
        )
        monitor = hosts.start(
            1,
            log,
            "monitor",
            "--run",
            "hosts",
            "--out",
            tmp_path / "hosts.mcap",
            "--summary",
            tmp_path / "monitor.json",
            *client,
        )
        for robots in ("0-15", "16-31"):
            hosts.start(2, log, "agent", "--run", "hosts", "--robots", robots, *client)
        codes = world.wait(timeout=240), monitor.wait(timeout=120)
    output = (tmp_path / "hosts.log").read_text(errors="replace")[-3000:]
    assert codes == (0, 0), output
    status, summary = (
        json.loads((tmp_path / "world.json").read_text()),
        json.loads((tmp_path / "monitor.json").read_text()),
    )
    assert status["phase"] == "done" and status["tick"] == 60 and status["held_steps"] == 0, output
    assert summary["phase"] == "done" and summary["agents"] == 2 and summary["states_recorded"] == 61
    assert summary["audited"] == 60 * 32 and summary["unaudited"] == 0 and summary["violations"] == 0
    assert summary["rejected_messages"] == 0 and summary["disconnected_ticks"] == 0
    logged, ticks = positions(tmp_path / "hosts.mcap")
    assert ticks == list(range(61))
    np.testing.assert_array_equal(logged, simulate(resolve("paper"), ticks=60, keep_positions=True).positions)
