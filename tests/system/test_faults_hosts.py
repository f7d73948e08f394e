"""Faults across real hosts (network namespaces on a bridge; needs root): the router, the world and
the monitor on host 0, one agent on host 1, another on host 2, every part a zenoh client of the
router (docs/deploy.md's open profile), zenoh's default timings (a 10 s lease).

- A host cut off: mid-run host 1's link goes down. Its agent's robots hold still (the world waits
  for their commands, to the deadline, until the router's lease on the lost session runs out and
  its claims vanish), the run goes on, and a replacement agent started on host 2 with `--adopt`
  adopts them; the run ends with every robot steered again. In `strict` and `safe` no link breaks;
  in the paper's own mode (`corner`) the breaks are reported, not judged.
- A partition that heals: host 1 cut off for longer than the lease, then back; its agent should
  steer its robots again (when the world's token comes back, its controllers take the world's
  tick again: agents/controller.py `restart`).
- A lossy, slow link: netem loss and delay on host 1's link, both ways, a light one and then a
  heavy one, then a clean link again; its robots hold still whenever a command misses the tick's
  deadline, and no link breaks in `strict` and `safe`. (`hosts.netem` uses `tc netem`, or, on a
  kernel without it, a userspace stand-in: see hosts.py.)

With TETHER_RELIABILITY set, each test appends JSON lines to that file (tools/reliability.py turns
them into docs/reliability.md), in the format of tests/system/test_hostile.py with three more
fields: {"test", "class", "case", "tried", "unit", "rejected": {"<process>/<reason>": n}, "lost",
"note"}. `rejected` has the world's held steps as `world/held` (a robot held still for want of a
timely command: expected, and always safe) beside the rejections counted by reason. `lost` is what
was lost that should not be: link breaks and disconnected ticks (`strict` and `safe`; in `corner`
they are in `note`), ticks missing from the log, robots not steered again by the end (in none of
the last TAIL ticks, or not by their new agent), and the release or the adoption missing from the
log's events; a run whose processes did not all end well reports `lost` null (unknown)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from conftest import decoder
from hosts import wait_for
from mcap.reader import make_reader

from tether.scenario import resolve

pytestmark = [pytest.mark.network, pytest.mark.process, pytest.mark.reliability]  # make reliability

ROBOTS = 32  # the paper's scenario
HOST1 = list(range(16))  # host 1's agent steers these, host 2's the others
HOST2 = list(range(16, ROBOTS))
TAIL = 20  # the last ticks, where every robot must be steered
GUARANTEED = ("strict", "safe")  # the bound modes that never break a link (docs/safe-bound.md)


@pytest.fixture(scope="module", autouse=True)
def warm_kernels():
    """Compile the kernels once, before any process starts (numba caches them on disk): a cache
    stale from an edited core would make every process of a run compile them at once, for long."""
    subprocess.run([sys.executable, "-m", "tether.warm"], check=True, timeout=600)


def report(row: dict) -> None:
    path = os.environ.get("TETHER_RELIABILITY")
    if path:
        with open(path, "a") as f:
            f.write(json.dumps(row) + "\n")


class Follow(threading.Thread):
    """Reads the world's output to its end: every line to `log`, the last progress tick kept."""

    def __init__(self, proc: subprocess.Popen, log: Path):
        super().__init__(daemon=True)
        self.proc, self.log, self.tick = proc, log, -1
        self.changed = threading.Condition()
        self.start()

    def run(self) -> None:
        with open(self.log, "w") as out:
            for raw in self.proc.stdout:
                line = raw.decode(errors="replace")
                out.write(line)
                out.flush()
                if line.startswith("progress "):
                    with self.changed:
                        self.tick = int(line.split()[1])
                        self.changed.notify_all()
        with self.changed:
            self.changed.notify_all()

    def until(self, tick: int, timeout: float) -> int:
        """Wait until the world is at `tick` or past it (its progress lines come every 0.5 s)."""
        end = time.monotonic() + timeout
        with self.changed:
            while self.tick < tick:
                left = end - time.monotonic()
                assert left > 0 and self.is_alive(), f"the world is at tick {self.tick}, not {tick}"
                self.changed.wait(min(left, 1.0))
        return self.tick


class Layout:
    """Router, world and monitor on host 0; agents where asked; each process's output in its own
    log under `folder`."""

    def __init__(self, hosts, folder: Path, run: str):
        self.hosts, self.folder, self.run = hosts, folder, run
        self.endpoint = f"tcp/{hosts.address(0)}:7447"
        self.client = ["--mode", "client", "--connect", self.endpoint]
        self.procs: dict[str, subprocess.Popen] = {}

    def start(self, host: int, name: str, *args) -> subprocess.Popen:
        with open(self.folder / f"{name}.log", "wb") as log:
            self.procs[name] = self.hosts.start(host, log, *args)
        return self.procs[name]

    def router(self) -> None:
        """Start the router and wait until it listens (a client's first connection is not retried)."""
        wait_for(self.folder / "router.log", "listening", self.start(0, "router", "router", "--listen", self.endpoint))

    def world(self, *args) -> Follow:
        summary = self.folder / "world.json"
        command = ["world", "paper", "--run", self.run, "--monitors", 1, "--start-timeout", 60, "--summary", summary]
        self.procs["world"] = self.hosts.start(0, subprocess.PIPE, *command, "--progress", *args, *self.client)
        return Follow(self.procs["world"], self.folder / "world.log")

    def monitor(self) -> None:
        out, summary = self.folder / "run.mcap", self.folder / "monitor.json"
        self.start(0, "monitor", "monitor", "--run", self.run, "--out", out, "--summary", summary, *self.client)

    def agent(self, host: int, name: str, *args) -> None:
        self.start(host, name, "agent", "--run", self.run, "--id", name, *args, *self.client)

    def wait(self, name: str, timeout: float) -> int | None:
        """Its exit code, or None if it is still running after `timeout` s."""
        try:
            return self.procs[name].wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def logs(self) -> str:
        return "\n".join(
            f"--- {p.name}:\n{p.read_text(errors='replace')[-1500:]}" for p in sorted(self.folder.glob("*.log"))
        )


class Log:
    """What a test reads back from the run's MCAP log."""

    def __init__(self, path: Path):
        topics = ["/world/state", "/robots/commands", "/monitor/connectivity", "/monitor/events", "/agents/stats"]
        self.by_topic: dict[str, list] = {t: [] for t in topics}
        with open(path, "rb") as f:
            for schema, channel, m in make_reader(f, validate_crcs=True).iter_messages(topics=topics):
                self.by_topic[channel.topic].append((decoder(schema).FromString(m.data), m.log_time))
        states = self.by_topic["/world/state"]
        self.ticks = [s.tick for s, _ in states]
        self.clock = np.array([t for _, t in states])  # when the monitor took each state in (ns)
        self.held = {s.tick: set(s.held) for s, _ in states}  # robots held in the step that led to it
        self.rejected = {s.tick: s.rejected for s, _ in states}  # the world's rejections so far
        self.links = {c.tick: (c.breaks, c.components) for c, _ in self.by_topic["/monitor/connectivity"]}
        self.events = [e.message for e, _ in self.by_topic["/monitor/events"]]
        self.stats = {s.agent: s for s, _ in self.by_topic["/agents/stats"]}
        self.steered = {  # tick -> robot -> the agent whose command the world took
            c.tick: {r: c.agents[a] for r, (ok, a) in enumerate(zip(c.answered, c.agent)) if ok}
            for c, _ in self.by_topic["/robots/commands"]
        }

    def tick_at(self, clock_ns: int) -> int:
        """The first tick the monitor took in at or after `clock_ns` (time.time_ns())."""
        k = int(np.searchsorted(self.clock, clock_ns))
        return self.ticks[min(k, len(self.ticks) - 1)]

    def claims(self, agent: str, verb: str, after: int = 0, before: int | None = None) -> tuple[int, int | None]:
        """How many robots the events say `agent` released, claimed or adopted (`verb`) at ticks in
        [after, before), and the tick of the first such event: the monitor logs each batch of
        claims it takes in."""
        pattern = rf"agent {agent} (?:joined and )?{verb} (\d+) robot\(s\)(?: and left)? at tick (\d+)"
        found = [(int(m.group(1)), int(m.group(2))) for text in self.events if (m := re.search(pattern, text))]
        found = [(n, k) for n, k in found if after <= k and (before is None or k < before)]
        return sum(n for n, _ in found), (found[0][1] if found else None)

    def held_steps(self, robots, ticks) -> Counter:
        """Per robot, the steps it was held still in the steps that led to `ticks`."""
        return Counter(r for k in ticks for r in self.held.get(k, ()) if r in robots)

    def unsteered_at_the_end(self, ticks: int, owners: dict[int, str] | None = None) -> list[int]:
        """The robots never steered in the last TAIL ticks (by their agent in `owners`, if given):
        not moving again. (A robot that misses a deadline there is held, and counted as such.)"""
        tail = [self.steered.get(k, {}) for k in range(ticks - TAIL, ticks)]
        wanted = owners or {}
        return sorted(r for r in range(ROBOTS) if not any(r in s and s[r] == wanted.get(r, s[r]) for s in tail))


def spans(ticks: list[int]) -> str:
    """`74-92, 831`: sorted ticks as runs of consecutive ones."""
    runs: list[list[int]] = []
    for k in ticks:
        if runs and k == runs[-1][1] + 1:
            runs[-1][1] = k
        else:
            runs.append([k, k])
    return ", ".join(f"{a}-{b}" if b > a else f"{a}" for a, b in runs) or "none"


def rejected(status: dict, summary: dict, log: Log) -> dict[str, int]:
    """The world's held steps, and every rejection by who counted it and why."""
    out = {"world/held": status["held_steps"]}
    out.update({f"world/{reason}": n for reason, n in status["rejected"].items()})
    agents: Counter = Counter()
    for name, stats in sorted(log.stats.items()):
        out.update({f"agent:{name}/{reason}": n for reason, n in stats.rejected.items()})
        agents.update(dict(stats.rejected))
    own = Counter(summary["rejected_by_reason"]) - Counter(status["rejected"]) - agents
    out.update({f"monitor/{reason}": n for reason, n in own.items()})
    return out


def finish(layout: Layout, world_timeout: float, agents: list[str], row: dict) -> None:
    """Wait for the world, the monitor and `agents` to end; if one did not end well, report `row`
    with `lost` unknown and fail, with the end of every log."""
    codes = {"world": layout.wait("world", world_timeout), "monitor": layout.wait("monitor", 60)}
    codes.update({name: layout.wait(name, 30) for name in agents})
    if codes != dict.fromkeys(codes, 0):
        report({**row, "tried": 1, "rejected": {}, "lost": None, "note": f"processes ended with {codes}"})
        raise AssertionError(f"{codes}\n{layout.logs()}")


# ------------------------------------------------------------------ a host cut off, an adopter takes over

TICKS_CUT, RATE_CUT, DEADLINE_CUT, CUT_AT = 900, 25, 0.25, 50
"""36 s at the rate: the claims of a cut host vanish 11 to 22 s after the cut (zenoh's lease), and
the world then runs as fast as it can until it is back on the rate's schedule."""


FULL = bool(os.environ.get("TETHER_RELIABILITY"))
CUT_BOUNDS = [*GUARANTEED, "default"] if FULL else ["strict"]
"""`make reliability` (TETHER_RELIABILITY set) runs each fault in both guaranteed modes and the cut
in the paper's own mode too (`default`: corner; reported, not judged); `make test` keeps to its
time budget with one guaranteed mode per fault: the cut in `strict`, the lossy link in `safe`."""
NETEM_BOUNDS = list(GUARANTEED) if FULL else ["safe"]


@pytest.mark.parametrize("bound", CUT_BOUNDS)
def test_a_cut_hosts_robots_hold_and_an_adopter_on_another_host_takes_them(hosts, tmp_path, bound):
    """`default`: no --bound, the paper scenario's own mode (corner), which may break links."""
    mode = resolve("paper").params.bound if bound == "default" else bound
    case = f"--bound {mode}" + (" (the paper's own)" if bound == "default" else "")
    row = {"test": f"test_faults_hosts::cut[{bound}]", "class": "host-cut-adopt", "case": case, "unit": "host cut"}
    layout, started = Layout(hosts, tmp_path, f"cut-{bound}"), time.monotonic()
    layout.router()
    chosen = [] if bound == "default" else ["--bound", bound]
    world = layout.world(*chosen, "--ticks", TICKS_CUT, "--rate", RATE_CUT, "--deadline", DEADLINE_CUT)
    layout.monitor()
    layout.agent(1, "b-agent", "--robots", "0-15")
    layout.agent(2, "c-agent", "--robots", "16-31")
    world.until(CUT_AT, 90)
    hosts.cut(1)
    cut_clock = time.time_ns()
    layout.agent(2, "d-adopter", "--adopt")  # it joins while the cut host's claims are still alive
    finish(layout, 120, ["c-agent", "d-adopter"], row)
    seconds = time.monotonic() - started
    cut_agent = layout.procs["b-agent"].poll()  # cut off, it leaves once its world has been gone 10 s
    output = layout.logs()

    status = json.loads((tmp_path / "world.json").read_text())
    summary = json.loads((tmp_path / "monitor.json").read_text())
    log = Log(tmp_path / "run.mcap")
    cut_at = log.tick_at(cut_clock)
    gone, released = log.claims("b-agent", "released", before=TICKS_CUT)
    taken, adopted = log.claims("d-adopter", "adopted")
    first_held = next((k for k in log.ticks if k > cut_at - 5 and set(HOST1) <= log.held[k]), None)
    back = next((k for k in log.ticks if k > (adopted or 0) and not set(HOST1) & log.held[k]), None)  # steered
    everyone = [k for k in log.ticks if len(log.held[k]) == ROBOTS and k > 0]
    ticks = range(1, TICKS_CUT + 1)
    cut_held, other_held = log.held_steps(HOST1, ticks), log.held_steps(HOST2, ticks)
    owners = {r: "d-adopter" for r in HOST1} | {r: "c-agent" for r in HOST2}
    unsteered = log.unsteered_at_the_end(TICKS_CUT, owners)
    clock = dict(zip(log.ticks, log.clock))
    missing = len(set(range(TICKS_CUT + 1)) - set(log.ticks))
    lost = missing + len(unsteered) + (gone != 16) + (taken != 16)
    if mode in GUARANTEED:
        lost += summary["link_breaks"] + summary["disconnected_ticks"]

    def since(k: int | None) -> str:
        return f"{(clock[k] - cut_clock) / 1e9:.1f} s after the cut" if k in clock else "?"

    note = (
        f"cut at tick {cut_at}; its robots held from tick {first_held}; the release of {gone} robots logged at "
        f"tick {released} ({since(released)}), the adoption of {taken} at tick {adopted} ({since(adopted)}); "
        f"steered again from tick {back} ({since(back)}; held steps of theirs after that: "
        f"{sum(log.held_steps(HOST1, range((back or 0) + 1, TICKS_CUT + 1)).values())}); "
        f"every robot held in {len(everyone)} ticks ({spans(everyone)}); held steps: "
        f"{sum(cut_held.values())} of the cut host's robots, {sum(other_held.values())} of the others; "
        f"link breaks {summary['link_breaks']}, disconnected ticks {summary['disconnected_ticks']}; "
        f"the cut agent {'left by itself' if cut_agent == 0 else 'was still running'}; {seconds:.0f} s"
    )
    report({**row, "tried": 1, "rejected": rejected(status, summary, log), "lost": lost, "note": note})
    print(note)
    assert status["phase"] == "done" and status["tick"] == TICKS_CUT, output
    assert missing == 0 and summary["states_recorded"] == TICKS_CUT + 1
    assert gone == taken == 16, [t for t in log.events if "agent" in t]
    assert first_held is not None and first_held <= cut_at + 15, (cut_at, first_held)
    assert back is not None, "the adopted robots were never all steered"
    assert cut_at < released <= adopted < back <= adopted + 10 < TICKS_CUT - TAIL, (cut_at, released, adopted, back)
    assert unsteered == [], unsteered
    assert status["held_steps"] >= 16 * (adopted - first_held)
    if mode in GUARANTEED:
        assert summary["link_breaks"] == 0 and summary["disconnected_ticks"] == 0
        assert summary["violations"] == 0


# ------------------------------------------------------------------ a partition that heals

TICKS_HEAL, RATE_HEAL, DEADLINE_HEAL, HEAL_AFTER = 600, 25, 0.1, 14.0


def test_a_healed_partition_gives_the_cut_agent_its_robots_back_and_it_steers_them_again(hosts, tmp_path):
    """Host 1 is cut off for HEAL_AFTER s (longer than zenoh's 10 s lease: the router drops its
    session, the claims vanish) and then comes back: its agent (told to wait 120 s for a vanished
    world) reconnects, its claims come back, and it should steer its robots again."""
    case = f"--bound strict, cut {HEAL_AFTER:g} s"
    row = {"test": "test_faults_hosts::heal", "class": "host-partition-heal", "case": case, "unit": "partition"}
    layout, started = Layout(hosts, tmp_path, "heal"), time.monotonic()
    layout.router()
    world = layout.world("--bound", "strict", "--ticks", TICKS_HEAL, "--rate", RATE_HEAL, "--deadline", DEADLINE_HEAL)
    layout.monitor()
    layout.agent(1, "b-agent", "--robots", "0-15", "--orphan-timeout", 120)
    layout.agent(2, "c-agent", "--robots", "16-31")
    world.until(CUT_AT, 90)
    hosts.cut(1)
    cut_clock = time.time_ns()
    time.sleep(HEAL_AFTER)
    hosts.cut(1, down=False)
    heal_clock = time.time_ns()
    finish(layout, 150, ["b-agent", "c-agent"], row)
    seconds = time.monotonic() - started
    output = layout.logs()

    status = json.loads((tmp_path / "world.json").read_text())
    summary = json.loads((tmp_path / "monitor.json").read_text())
    log = Log(tmp_path / "run.mcap")
    cut_at, healed_at = log.tick_at(cut_clock), log.tick_at(heal_clock)
    gone, released = log.claims("b-agent", "released", before=TICKS_HEAL)  # (not its leaving at the end)
    back, rejoined = log.claims("b-agent", "(?:claimed|adopted)", after=released or TICKS_HEAL)
    stats = log.stats.get("b-agent")
    refused = dict(stats.rejected) if stats else {}
    unsteered = log.unsteered_at_the_end(TICKS_HEAL)
    missing = len(set(range(TICKS_HEAL + 1)) - set(log.ticks))
    steered_after = sum(1 for k in range(healed_at, TICKS_HEAL) if set(HOST1) <= set(log.steered.get(k, {})))
    lost = missing + len(unsteered) + summary["link_breaks"] + summary["disconnected_ticks"]
    note = (
        f"cut at tick {cut_at} for {HEAL_AFTER:g} s, healed at tick {healed_at}; the release of {gone} robots "
        f"logged at tick {released}, their claims back ({back} robots) at tick {rejoined}; the cut agent then "
        f"rejected {refused or 'no'} readings and steered all its robots in {steered_after} of the "
        f"{TICKS_HEAL - healed_at} ticks after the heal; robots not steered in the last {TAIL} ticks: "
        f"{len(unsteered)}; held steps {status['held_steps']}; link breaks {summary['link_breaks']}; {seconds:.0f} s"
    )
    report({**row, "tried": 1, "rejected": rejected(status, summary, log), "lost": lost, "note": note})
    print(note)
    assert status["phase"] == "done" and missing == 0, output
    assert summary["link_breaks"] == 0 and summary["disconnected_ticks"] == 0
    assert gone == back == 16, [t for t in log.events if "agent" in t]
    assert unsteered == [], (unsteered, note)


# ------------------------------------------------------------------ a lossy, slow link

TICKS_NETEM, RATE_NETEM, DEADLINE_NETEM = 400, 25, 0.15
PHASES = [  # (from tick, netem on host 1's link, both ways); the last one: a clean link again
    (40, ("loss", "10%", "delay", "20ms")),
    (180, ("loss", "12%", "delay", "40ms")),
    (300, ()),
]


@pytest.mark.parametrize("bound", NETEM_BOUNDS)
def test_a_lossy_slow_link_holds_its_hosts_robots_and_breaks_no_link(hosts, tmp_path, bound):
    layout, started = Layout(hosts, tmp_path, f"netem-{bound}"), time.monotonic()
    hosts.netem(1)  # a clean link to begin with (with no netem in the kernel: through the shaper already)
    layout.router()
    world = layout.world("--bound", bound, "--ticks", TICKS_NETEM, "--rate", RATE_NETEM, "--deadline", DEADLINE_NETEM)
    layout.monitor()
    layout.agent(1, "b-agent", "--robots", "0-15")
    layout.agent(2, "c-agent", "--robots", "16-31")
    changed = []
    for tick, spec in PHASES:
        world.until(tick, 120)
        hosts.netem(1, *spec, inbound=True) if spec else hosts.clear(1)
        changed.append(time.time_ns())
    row = {"test": f"test_faults_hosts::netem[{bound}]", "class": "netem-loss-delay", "case": f"--bound {bound}"}
    finish(layout, 120, ["b-agent", "c-agent"], row)
    seconds = time.monotonic() - started
    output = layout.logs()

    status = json.loads((tmp_path / "world.json").read_text())
    summary = json.loads((tmp_path / "monitor.json").read_text())
    log = Log(tmp_path / "run.mcap")
    missing = sorted(set(range(TICKS_NETEM + 1)) - set(log.ticks))
    unsteered = log.unsteered_at_the_end(TICKS_NETEM)
    starts = [log.tick_at(ns) for ns in changed] + [TICKS_NETEM + 1]
    clock = dict(zip(log.ticks, log.clock))
    reasons = ", ".join(f"{r} {n}" for r, n in sorted(status["rejected"].items())) or "none"
    why = next(iter(status["rejected"])) if len(status["rejected"]) == 1 else "rejected"  # (by tick: totals only)
    rows, measured = [], []
    for (first, end), (_, spec) in zip(zip(starts, starts[1:]), PHASES):
        ticks = [k for k in range(first, end) if k in log.held]
        held1, held2 = log.held_steps(HOST1, ticks), log.held_steps(HOST2, ticks)
        missed = sum(1 for k in ticks if set(HOST1) & log.held[k])
        breaks = sum(log.links.get(k, (0, 1))[0] for k in ticks)
        apart = sum(1 for k in ticks if log.links.get(k, (0, 1))[1] > 1)
        took = np.diff([clock[k] for k in [ticks[0] - 1, *ticks] if k in clock]) / 1e9
        gone = len([k for k in range(first, end) if k in missing])
        worst = max((held1[r] for r in HOST1), default=0)
        tail = len(unsteered) if not spec else 0
        lost = breaks + apart + gone + tail
        case = f"--bound {bound}, " + (f"netem {' '.join(spec)}" if spec else "the link clean again")
        note = (
            f"ticks {first}-{end - 1}: {missed} of {len(ticks)} ticks held some of the host's robots; "
            f"held steps per robot of the host {min((held1[r] for r in HOST1), default=0)}-{worst}, "
            f"of the other host's robots {sum(held2.values())} in all; tick seconds median "
            f"{np.median(took):.3f}, p90 {np.quantile(took, 0.9):.3f}, max {took.max():.3f} "
            f"(deadline {DEADLINE_NETEM}); link breaks {breaks}, disconnected ticks {apart}"
        )
        if not spec:
            note += f"; world rejections over the run: {reasons}; {seconds:.0f} s"
        measured.append(note)
        rows.append(
            {
                **row,
                "case": case,
                "tried": 16 * len(ticks),
                "unit": "commands due from the host",
                "rejected": {
                    "world/held": sum(held1.values()) + sum(held2.values()),
                    f"world/{why}": int(log.rejected[ticks[-1]] - log.rejected.get(first - 1, 0)),
                },
                "lost": lost,
                "note": note,
            }
        )
    for row in rows:
        report(row)
    print("\n".join(measured))
    assert status["phase"] == "done" and status["tick"] == TICKS_NETEM, output
    assert missing == [] and summary["states_recorded"] == TICKS_NETEM + 1
    assert unsteered == [], unsteered
    assert summary["link_breaks"] == 0 and summary["disconnected_ticks"] == 0 and summary["violations"] == 0
    assert status["held_steps"] == summary["held_steps"] == sum(len(h) for h in log.held.values())
    assert all(row["rejected"]["world/held"] > 0 for row in rows[:-1]), measured  # misses did happen
    assert all(row["lost"] == 0 for row in rows), measured
