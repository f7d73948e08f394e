"""Adopters with real processes: agents started together with `--adopt` split the robots within
one robot of each other, and again when one of them leaves; an agent given `--robots` started
together with an adopter steers its robots, and the adopter the rest.

The test watches the run's claim tokens from a session of its own and computes each robot's owner
by the rule the world applies (`tether.wire.claims`), so what it measures is what the world sees.
With TETHER_RELIABILITY set, each test appends one JSON line per case to that file (class
`adopters-split`, `given-before-adopter`; tools/reliability.py turns them into docs/reliability.md):
`lost` counts the robots beyond the one-robot spread, plus any robot left unowned, plus the given
robots the given agent did not get."""

import json
import os
import signal
import time
from collections import Counter

import pytest
import zenoh
from conftest import reap
from conftest import spawn as start

from tether import bus
from tether.launch import free_port
from tether.wire import claims, keys

pytestmark = pytest.mark.process
N = 32  # the paper's robots
SETTLE = 60.0  # seconds a split may take to settle, under load


def report(row: dict) -> None:
    path = os.environ.get("TETHER_RELIABILITY")
    if path:
        with open(path, "a") as f:
            f.write(json.dumps(row) + "\n")


class Owners:
    """The run's claims as the world sees them, from a liveliness subscriber of our own."""

    def __init__(self, session: zenoh.Session, run: str):
        self.holders = claims.Holders(run, N)
        fifo = zenoh.handlers.FifoChannel(bus.FIFO_CAPACITY)
        self.sub = session.liveliness().declare_subscriber(keys.claims(run), fifo, history=True)

    def look(self) -> Counter:
        for sample in bus.drain(self.sub):
            self.holders.update(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)
        return Counter(self.holders.owners.values())

    def until(self, good, since: float, seconds: float = SETTLE) -> tuple[Counter, float]:
        """Wait for `good(count)` to hold for 1 s running (no handover under way); the count and
        the seconds from `since` (a monotonic time) until it first held for good."""
        begun, held_since = since, None
        while time.monotonic() - begun < seconds:
            count = self.look()
            if good(count) and all(len(h) == 1 for h in self.holders.held.values() if h):
                held_since = held_since or time.monotonic()
                if time.monotonic() - held_since >= 1.0:
                    return count, held_since - since
            else:
                held_since = None
            time.sleep(0.05)
        return self.look(), float("nan")


def even(names: list[str]):
    def good(count: Counter) -> bool:
        shares = [count.get(a, 0) for a in names]
        return sum(shares) == N and max(shares) - min(shares) <= 1

    return good


def world(run: str, at: str, log):
    return start("world", "paper", "--ticks", 4000, "--rate", 20, "--run", run, "--listen", at, log=log)


def agent(run: str, at: str, name: str, *args, log=None):
    return start("agent", "--run", run, "--connect", at, "--id", name, *args, log=log)


@pytest.mark.parametrize("n", [2, pytest.param(3, marks=pytest.mark.slow), pytest.param(4, marks=pytest.mark.slow)])
def test_adopters_joining_together_split_within_one_and_again_when_one_leaves(tmp_path, n):
    run, at = f"adopt{n}", f"tcp/127.0.0.1:{free_port()}"
    # ids whose order is not the order they start in
    names = [f"{'zyxw'[k]}-adopter{k}" if k % 2 else f"{'abcd'[k]}-adopter{k}" for k in range(n)]
    procs = [world(run, at, tmp_path / "world.log")]
    try:
        with bus.open_session(bus.config(connect=[at])) as session:
            owners = Owners(session, run)
            began = time.monotonic()
            procs += [agent(run, at, a, "--adopt", log=tmp_path / f"{a}.log") for a in names]
            joined, took = owners.until(even(names), began)
            shares = [joined.get(a, 0) for a in names]
            began = time.monotonic()
            procs[-1].send_signal(signal.SIGTERM)  # the last one leaves
            left, took_left = owners.until(even(names[:-1]), began)
            after = [left.get(a, 0) for a in names[:-1]]
    finally:
        reap(*procs)
    lost = lambda shares: max(0, max(shares) - min(shares) - 1) + N - sum(shares)  # noqa: E731
    report(
        {
            "test": "test_adopters::split",
            "class": "adopters-split",
            "case": f"{n} adopters, then one leaves",
            "unit": "joins and leaves",
            "tried": 2,
            "lost": lost(shares) + lost(after),
            "note": f"{n} adopters started together: robots {'/'.join(map(str, shares))}, "
            f"{took:.1f} s after they started; one left (SIGTERM): {'/'.join(map(str, after))}, "
            f"{took_left:.1f} s after the signal",
        }
    )
    assert sum(shares) == N and max(shares) - min(shares) <= 1, (shares, took)
    assert sum(after) == N and max(after) - min(after) <= 1, (after, took_left)


def test_an_agent_given_robots_gets_them_before_an_adopter(tmp_path):
    run, at = "given1", f"tcp/127.0.0.1:{free_port()}"
    given, adopter = "z-given", "a-adopter"  # the adopter's id is the smaller one
    procs = [world(run, at, tmp_path / "world.log")]
    try:
        with bus.open_session(bus.config(connect=[at])) as session:
            owners = Owners(session, run)
            began = time.monotonic()
            procs += [
                agent(run, at, adopter, "--adopt", log=tmp_path / "adopter.log"),
                agent(run, at, given, "--robots", "0-15", log=tmp_path / "given.log"),
            ]
            count, took = owners.until(lambda c: c.get(given) == 16 and c.get(adopter) == 16, began)
            mine = sorted(r for r, a in owners.holders.owners.items() if a == given)
    finally:
        reap(*procs)
    report(
        {
            "test": "test_adopters::given",
            "class": "given-before-adopter",
            "case": "--robots 0-15 and --adopt started together",
            "unit": "joins",
            "tried": 1,
            "lost": len(set(range(16)) - set(mine)) + N - sum(count.values()),
            "note": f"the given agent steers {len(mine)} of its 16, the adopter {count.get(adopter, 0)}, "
            f"settled {took:.1f} s after the two started",
        }
    )
    assert mine == list(range(16)) and count.get(adopter) == 16, (count, took)
