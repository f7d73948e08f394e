"""Several real hosts on one machine: network namespaces on a bridge, for the tests of what
crosses a network (needs root and iproute2). Each host is a namespace with one veth link.

`netem()` shapes a host's link with `tc netem` where the kernel has it (CONFIG_NET_SCH_NETEM);
where it has not, the host's link is routed, the first time, through a namespace of its own in
which `python hosts.py shape` forwards every frame between the two veths by packet sockets,
dropping and delaying frames as `netem loss P% delay Dms` would (random loss per frame, a fixed
delay, order kept; GSO frames travel whole, as through netem)."""

import os
import random
import select
import socket
import subprocess
import sys
import time
from collections import deque
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def wait_for(log: Path, text: str, proc: subprocess.Popen, seconds: float = 30.0) -> None:
    """Until `text` is in the log file `log` (a router's "listening": a client's first connection
    is not retried, so the router must listen before the others start), while `proc` runs."""
    until = time.monotonic() + seconds
    while text not in log.read_text(errors="replace"):
        assert proc.poll() is None and time.monotonic() < until, log.read_text(errors="replace")[-2000:]
        time.sleep(0.05)


class Hosts:
    """`count` namespaces, host i at 10.77.<net>.(i+1)/24 on a bridge of their own."""

    made = 0  # hosts built by this process: each set gets names of its own

    def __init__(self, count: int):
        Hosts.made += 1
        tag = (os.getpid() * 7 + Hosts.made) % 10000
        while (
            any(Path(f"/sys/class/net/tt{tag}{end}").exists() for end in ("br", "v0"))
            or Path(f"/run/netns/tt{tag}h0").exists()
        ):  # names another set holds (another process's, or one left behind): the next tag
            tag = (tag + 1) % 10000
        self.tag = tag
        self.names = [f"tt{tag}h{i}" for i in range(count)]
        self.bridge, self.net = f"tt{tag}br", tag % 250
        self.procs: list[subprocess.Popen] = []
        self.shapers: dict[int, subprocess.Popen] = {}  # host -> its userspace shaper
        self.middles: list[str] = []  # the shapers' namespaces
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

    def start(self, i: int, log, *args, env: dict | None = None) -> subprocess.Popen:
        """`tether *args` on host i, its output to `log`; `env`: variables to add to its environment."""
        proc = subprocess.Popen(
            ["ip", "netns", "exec", self.names[i], sys.executable, "-m", "tether", *map(str, args)],
            cwd=ROOT,
            stdout=log,
            stderr=subprocess.STDOUT,
            env={**os.environ, **env} if env else None,
        )
        self.procs.append(proc)
        return proc

    def cut(self, i: int, down: bool = True) -> None:
        """Take host i's link down (or up again): the host drops off the network."""
        self.ip("-n", self.names[i], "link", "set", self._inside(i), "down" if down else "up")

    def netem(self, i: int, *spec: str, inbound: bool = False) -> None:
        """Shape host i's link like `tc netem`, e.g. netem(1, "loss", "10%", "delay", "50ms"): what
        the host sends, and with `inbound` what it receives too; no spec: a clean link (netem with
        nothing to do). With no netem in the kernel, a userspace shaper does it (the module's doc):
        only `loss P%` and `delay Dms` then."""
        if netem_in_kernel():
            self._tc(i, "replace", *spec)
            self._tc(i, "replace", *(spec if inbound else ()), outside=True)
            return
        shaper = self._shaper(i)
        loss, delay = parse_netem(spec)
        shaper.stdin.write(f"{loss} {delay} {loss if inbound else 0} {delay if inbound else 0}\n")
        shaper.stdin.flush()
        assert shaper.stdout.readline().strip() == "set", f"the shaper of host {i} is gone"

    def clear(self, i: int) -> None:
        """A clean link for host i again, both ways."""
        if netem_in_kernel():
            for outside in (False, True):
                self._tc(i, "del", check=False, outside=outside)
        elif i in self.shapers:
            self.netem(i)

    def _tc(self, i: int, verb: str, *spec: str, check: bool = True, outside: bool = False) -> None:
        where = ["tc"] if outside else ["ip", "netns", "exec", self.names[i], "tc"]
        device = f"tt{self.tag}v{i}" if outside else self._inside(i)
        subprocess.run(
            [*where, "qdisc", verb, "dev", device, "root", *(["netem", *spec] if verb != "del" else [])],
            check=check,
            capture_output=True,
        )

    def _shaper(self, i: int) -> subprocess.Popen:
        """Host i's userspace shaper, started the first time: host i's link end on the bridge moves
        into a namespace of its own, a new veth pair joins that namespace to the bridge, and the
        shaper forwards between the two."""
        if i in self.shapers:
            return self.shapers[i]
        middle, host_end, bridge_end = f"tt{self.tag}m{i}", f"tt{self.tag}v{i}", f"tt{self.tag}x{i}"
        self.middles.append(middle)
        self.ip("netns", "add", middle)
        self.ip("link", "set", host_end, "netns", middle)
        self.ip("link", "add", f"tt{self.tag}w{i}", "type", "veth", "peer", "name", bridge_end)
        self.ip("link", "set", f"tt{self.tag}w{i}", "master", self.bridge)
        self.ip("link", "set", f"tt{self.tag}w{i}", "up")
        self.ip("link", "set", bridge_end, "netns", middle)
        for device in (host_end, bridge_end):
            self.ip("-n", middle, "link", "set", device, "promisc", "on", "up")
        shaper = subprocess.Popen(
            ["ip", "netns", "exec", middle, sys.executable, __file__, "shape", host_end, bridge_end],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert shaper.stdout.readline().strip() == "ready", f"the shaper of host {i} did not start"
        self.shapers[i] = shaper
        return shaper

    def _inside(self, i: int) -> str:
        return f"tt{self.tag}e{i}"

    def close(self) -> None:
        for proc in [*self.procs, *self.shapers.values()]:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
        for name in [*self.names, *self.middles]:
            subprocess.run(["ip", "netns", "del", name], capture_output=True)
        subprocess.run(["ip", "link", "del", self.bridge], capture_output=True)


def netem_in_kernel() -> bool:
    """Whether `tc netem` works here (tried once, on a veth pair in a scratch namespace)."""
    global NETEM
    if NETEM is None:
        scratch = f"ttnetem{os.getpid() % 100000}"
        subprocess.run(["ip", "netns", "add", scratch], capture_output=True)
        try:
            run = ["ip", "-n", scratch]
            subprocess.run([*run, "link", "add", "a", "type", "veth", "peer", "name", "b"], capture_output=True)
            tc = ["ip", "netns", "exec", scratch, "tc", "qdisc", "add", "dev", "a", "root", "netem", "delay", "1ms"]
            NETEM = subprocess.run(tc, capture_output=True).returncode == 0
        finally:
            subprocess.run(["ip", "netns", "del", scratch], capture_output=True)
    return NETEM


NETEM: bool | None = None


def parse_netem(spec) -> tuple[float, float]:
    """(loss fraction, delay s) of a netem spec of `loss P%` and `delay Dms` (either, both, none)."""
    loss, delay, words = 0.0, 0.0, list(spec)
    while words:
        word, value = words.pop(0), words.pop(0) if words else ""
        if word == "loss" and value.endswith("%"):
            loss = float(value[:-1]) / 100
        elif word == "delay" and value.endswith("ms"):
            delay = float(value[:-2]) / 1000
        elif word == "delay" and value.endswith("s"):
            delay = float(value[:-1])
        else:
            raise ValueError(f"the userspace shaper does loss P% and delay Dms only, not {word} {value}")
    return loss, delay


# ------------------------------------------------------------------ the userspace shaper

ETH_P_ALL, PACKET_OUTGOING, SOL_PACKET, PACKET_VNET_HDR = 0x0003, 4, 263, 15


def shape(host_end: str, bridge_end: str) -> None:
    """Forward every frame between two interfaces, each way with its own loss and delay, set by
    stdin lines `LOSS DELAY LOSS DELAY` (from the host, then to it; fractions and seconds). Frames
    keep their virtio-net header, so GSO frames and offloaded checksums cross as they came. Prints
    `ready`, then `set` per line."""
    ends = {}
    for name in (host_end, bridge_end):
        sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        sock.setsockopt(SOL_PACKET, PACKET_VNET_HDR, 1)
        sock.bind((name, 0))
        sock.setblocking(False)
        ends[name] = sock
    way = {host_end: "out", bridge_end: "in"}
    settings = {"out": (0.0, 0.0), "in": (0.0, 0.0)}
    queues: dict[str, deque] = {"out": deque(), "in": deque()}
    sink = {"out": ends[bridge_end], "in": ends[host_end]}
    rng = random.Random(int.from_bytes(os.urandom(8), "little"))
    print("ready", flush=True)
    control, pending = sys.stdin.fileno(), b""
    while True:
        now = time.monotonic()
        due = [q[0][0] for q in queues.values() if q]
        timeout = max(0.0, min(due) - now) if due else 1.0
        readable, _, _ = select.select([control, *ends.values()], [], [], timeout)
        for source in readable:
            if source is control:
                chunk = os.read(control, 4096)
                if not chunk:
                    return
                *lines, pending = (pending + chunk).split(b"\n")
                for line in lines:
                    out_loss, out_delay, in_loss, in_delay = map(float, line.split())
                    settings.update(out=(out_loss, out_delay), **{"in": (in_loss, in_delay)})
                    print("set", flush=True)
                continue
            name = next(n for n, s in ends.items() if s is source)
            while True:
                try:
                    data, address = source.recvfrom(1 << 17)
                except BlockingIOError:
                    break
                if address[2] == PACKET_OUTGOING:
                    continue  # what this shaper sent, seen on its way out
                loss, delay = settings[way[name]]
                if loss and rng.random() < loss:
                    continue
                queues[way[name]].append((time.monotonic() + delay, data))
        now = time.monotonic()
        for direction, queue in queues.items():
            while queue and queue[0][0] <= now:
                data = queue.popleft()[1]
                try:
                    sink[direction].send(data)
                except OSError:
                    pass  # (a frame the other end refuses is lost, as on a wire)


if __name__ == "__main__" and sys.argv[1:2] == ["shape"]:
    shape(*sys.argv[2:4])
