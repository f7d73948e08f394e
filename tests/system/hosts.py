"""Several real hosts on one machine: network namespaces on a bridge, for the tests of what
crosses a network (needs root and iproute2). Each host is a namespace with one veth link."""

import os
import subprocess
import sys

from conftest import ROOT


class Hosts:
    """`count` namespaces, host i at 10.77.<net>.(i+1)/24 on a bridge of their own."""

    made = 0  # hosts built by this process: each set gets names of its own

    def __init__(self, count: int):
        Hosts.made += 1
        tag = self.tag = (os.getpid() * 7 + Hosts.made) % 10000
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

    def cut(self, i: int, down: bool = True) -> None:
        """Take host i's link down (or up again): the host drops off the network."""
        self.ip("-n", self.names[i], "link", "set", self._inside(i), "down" if down else "up")

    def netem(self, i: int, *spec: str) -> None:
        """`tc netem` on host i's link, e.g. netem(1, "loss", "10%", "delay", "50ms")."""
        subprocess.run(
            [
                "ip",
                "netns",
                "exec",
                self.names[i],
                "tc",
                "qdisc",
                "replace",
                "dev",
                self._inside(i),
                "root",
                "netem",
                *spec,
            ],
            check=True,
            capture_output=True,
        )

    def _inside(self, i: int) -> str:
        return f"tt{self.tag}e{i}"

    def close(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
        for name in self.names:
            subprocess.run(["ip", "netns", "del", name], capture_output=True)
        subprocess.run(["ip", "link", "del", self.bridge], capture_output=True)
