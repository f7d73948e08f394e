"""A run over several hosts: network namespaces on a bridge, each part of the run on its own host,
all of them zenoh clients of a `tether router` (a Python session, no zenohd). Needs root."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, positions

from tether.scenario import resolve
from tether.sim import simulate

pytestmark = [pytest.mark.network, pytest.mark.process]


class Hosts:
    """`count` namespaces, host i at 10.77.<net>.(i+1)/24 on a bridge of their own."""

    def __init__(self, count: int):
        tag = os.getpid() % 10000
        self.names = [f"tt{tag}h{i}" for i in range(count)]
        self.bridge, self.net = f"tt{tag}br", tag % 250
        self.procs: list[subprocess.Popen] = []
        try:
            self._build(tag)
        except subprocess.CalledProcessError as exc:
            self.close()
            raise AssertionError(f"could not build the hosts: {exc.cmd}: {exc.stderr!r}") from None

    def _build(self, tag: int) -> None:
        self.ip("link", "add", self.bridge, "type", "bridge")
        self.ip("link", "set", self.bridge, "up")
        for i, name in enumerate(self.names):
            outside, inside = f"tt{tag}v{i}", f"tt{tag}e{i}"
            self.ip("netns", "add", name)
            self.ip("link", "add", outside, "type", "veth", "peer", "name", inside)
            self.ip("link", "set", outside, "master", self.bridge)
            self.ip("link", "set", outside, "up")
            self.ip("link", "set", inside, "netns", name)
            self.ip("-n", name, "addr", "add", f"{self.address(i)}/24", "dev", inside)
            self.ip("-n", name, "link", "set", inside, "up")
            self.ip("-n", name, "link", "set", "lo", "up")

    def address(self, i: int) -> str:
        return f"10.77.{self.net}.{i + 1}"

    @staticmethod
    def ip(*args: str) -> None:
        subprocess.run(["ip", *args], check=True, capture_output=True)

    def start(self, i: int, log, *args) -> subprocess.Popen:
        proc = subprocess.Popen(
            ["ip", "netns", "exec", self.names[i], sys.executable, "-m", "tether", *map(str, args)],
            cwd=ROOT,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        self.procs.append(proc)
        return proc

    def close(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
        for name in self.names:
            subprocess.run(["ip", "netns", "del", name], capture_output=True)
        subprocess.run(["ip", "link", "del", self.bridge], capture_output=True)


@pytest.fixture
def hosts():
    if os.geteuid() != 0 or shutil.which("ip") is None:
        pytest.skip("network namespaces need root and iproute2")
    made = Hosts(3)
    yield made
    made.close()


def test_world_monitor_and_agents_on_other_hosts_through_a_router(hosts, tmp_path):
    router = f"tcp/{hosts.address(0)}:7447"
    client = ["--mode", "client", "--connect", router]
    with open(tmp_path / "hosts.log", "wb") as log:
        hosts.start(0, log, "router", "--listen", router)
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
