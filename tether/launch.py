"""`tether run`: the world, K agents and the monitor as separate OS processes on loopback (zenoh
peer mode, multicast scouting off, explicit endpoints). The launcher owns its children: a child
that fails is named at once with the end of its own log; SIGTERM, SIGINT and SIGHUP end all of
them (the monitor closes its log) and the launcher; a child outlives a killed launcher by a
moment only (the kernel signals it)."""

from __future__ import annotations

import ctypes
import json
import math
import os
import random
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from tether.errors import Incomplete, Interrupted, RunError

POLL = 0.05  # seconds between looks at the children (a look is a non-blocking wait: cheap)
TAIL = 12  # lines of a failed child's log in the error
STALL = 30.0  # seconds a finishing monitor may go without writing to its log
SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)


@dataclass(frozen=True)
class Plan:
    scenario: str = "paper"
    agents: int = 2
    out: Path = Path("runs/paper.mcap")
    summary: Path | None = None
    endpoint: str | None = None
    deadline: float = 1.0  # seconds a tick waits for its commands; math.inf: for every one
    start_timeout: float | None = None  # None: 60 s plus 50 ms a robot (zenoh declarations cost more with N)
    run: str | None = None
    scenario_args: tuple[str, ...] = field(default_factory=tuple)  # --ticks, --seed, ... as given to `tether run`
    monitor_args: tuple[str, ...] = field(default_factory=tuple)  # record options (see `tether monitor --help`)


_GIVEN: set[int] = set()


def _ephemeral_floor() -> int:
    try:
        return int(Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 32768


def free_port() -> int:
    """A loopback TCP port free now, below the kernel's ephemeral range where one exists: a port
    the kernel hands out would be free to bind now and taken a moment later by some process's
    outgoing connection (a zenoh session connecting elsewhere), before the listener binds it."""
    rng, top = random.SystemRandom(), _ephemeral_floor()
    for _ in range(64 if top > 20000 else 0):
        port = rng.randrange(20000, top)
        if port in _GIVEN:  # (a port given out already may not be bound yet)
            continue
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            _GIVEN.add(port)
            return port
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def blocks(robots: int, parts: int) -> list[str]:
    """Split robots 0..robots-1 into `parts` contiguous ranges, as `--robots` specs."""
    edges = [round(k * robots / parts) for k in range(parts + 1)]
    return [f"{a}-{b - 1}" for a, b in zip(edges, edges[1:]) if b > a]


def start_timeout(robots: int) -> float:
    """Seconds a world waits for every robot's controller: zenoh declarations cost more with N."""
    return 60.0 + 0.05 * robots


def agent_commands(run: str, robots: int, agents: int, connect: list[str]) -> list[list[str]]:
    """`tether agent` arguments of a run's K agents as `tether run` starts them: a block of the
    robots each, the last one taking newcomers too (§VII), listening on loopback, connecting to
    `connect`."""
    specs = blocks(robots, agents)
    return [
        ["agent", "--run", run, *(["--newcomers"] if k == len(specs) - 1 else []), "--robots", spec]
        + ["--listen", "tcp/127.0.0.1:0", *[arg for endpoint in connect for arg in ("--connect", endpoint)]]
        for k, spec in enumerate(specs)
    ]


def run_name(scenario: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9_-]", "-", Path(scenario).stem)[:40] or "run"
    return f"{stem}-{os.getpid()}"


def logs_of(out: Path) -> Path:
    """The folder of the run's processes' logs: runs/x.logs/ for --out runs/x.mcap."""
    return out.parent / f"{out.stem}.logs"


LAUNCHER = "TETHER_LAUNCHER"  # the launcher's pid, in its children's environment


def die_with_launcher() -> None:
    """In a child of `tether run`: have the kernel send SIGTERM when the launcher dies, however it
    dies (Linux's PR_SET_PDEATHSIG), and leave now if it already has."""
    launcher = os.environ.pop(LAUNCHER, None)
    if launcher is None or not sys.platform.startswith("linux"):
        return
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)
    if os.getppid() != int(launcher):
        sys.exit(Interrupted(signal.SIGTERM).code)


def tail(path: Path, lines: int = TAIL) -> str:
    try:
        text = path.read_text(errors="replace").rstrip().splitlines()
    except OSError:
        return "(no log)"
    return "\n".join(f"    {line}" for line in text[-lines:]) or "    (its log is empty)"


class Processes:
    """Children of one run, each logging to its own file."""

    def __init__(self, logs: Path):
        self.logs = logs
        logs.mkdir(parents=True, exist_ok=True)
        self.children: dict[str, subprocess.Popen] = {}

    def start(self, name: str, args: list[str], stdout=None) -> subprocess.Popen:
        with open(self.logs / f"{name}.log", "wb") as log:
            child = subprocess.Popen(
                [sys.executable, "-m", "tether", *args],
                stdout=stdout or log,
                stderr=log,
                stdin=subprocess.DEVNULL,
                env={**os.environ, LAUNCHER: str(os.getpid())},
            )
        self.children[name] = child
        return child

    def failure(self, name: str) -> RunError:
        code = self.children[name].returncode
        how = f"was killed by signal {-code}" if code is not None and code < 0 else f"exited with code {code}"
        return RunError(f"the {name} {how}; the end of {self.logs / name}.log:\n{tail(self.logs / f'{name}.log')}")

    def check(self) -> None:
        """Raise the failure of the first child that has failed (exited with an error or a signal;
        Incomplete's code is the world's and the monitor's to give, and is judged by the caller)."""
        for name, child in self.children.items():
            code = child.poll()
            if code is not None and code not in (0, Incomplete.code):
                raise self.failure(name)

    def stop(self, graces: dict[str, float]) -> dict[str, int | None]:
        """Interrupt whatever still runs, then kill what ignores it after its grace (seconds, by
        name; 1 s for any other); every child is reaped. (A child still opening its zenoh session
        cannot act on a signal until the open returns: nothing is lost by killing it.)"""
        for child in self.children.values():
            if child.poll() is None:
                child.send_signal(signal.SIGINT)
        started = time.monotonic()
        for name, child in self.children.items():
            try:
                child.wait(max(0.05, started + graces.get(name, 1.0) - time.monotonic()))
            except subprocess.TimeoutExpired:
                child.kill()
                child.wait()
        return {name: child.returncode for name, child in self.children.items()}


@contextmanager
def signals_raise() -> Iterator[None]:
    """SIGTERM, SIGINT and SIGHUP raise Interrupted in the launcher while it runs its children."""

    def handler(signum, frame):
        raise Interrupted(signum)

    previous = {s: signal.signal(s, handler) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def follow(stream, on_progress: Callable[[int, int, float], None] | None, first: list) -> threading.Thread:
    """Read the world's progress lines as they come (always: a pipe nobody reads fills and stalls it);
    `first` gets the perf_counter time of the first one (the world's first tick begins)."""

    def pump():
        for line in stream:
            parts = line.split()
            if len(parts) == 4 and parts[0] == b"progress":
                if not first:
                    first.append(time.perf_counter())
                if on_progress is not None:
                    on_progress(int(parts[1]), int(parts[2]), float(parts[3]))

    thread = threading.Thread(target=pump, daemon=True, name="tether-progress")
    thread.start()
    return thread


def finish(procs: Processes, log: Path) -> None:
    """Wait for the monitor to take in the whole run: as long as its log keeps growing."""
    size, since = -1, time.monotonic()
    monitor = procs.children["monitor"]
    while monitor.poll() is None:
        procs.check()
        now = log.stat().st_size if log.exists() else 0
        if now != size:
            size, since = now, time.monotonic()
        elif time.monotonic() - since > STALL:
            raise RunError(
                f"the monitor stopped recording and did not finish; the end of its log:\n"
                f"{tail(procs.logs / 'monitor.log')}"
            )
        time.sleep(POLL)


def run(plan: Plan, robots: int, on_progress: Callable[[int, int, float], None] | None = None) -> dict:
    """Run the scenario end to end; the monitor's summary (also written to plan.summary). Raises
    RunError naming a failed child, Interrupted on a signal, Incomplete for a run that ended early."""
    started, launched = time.perf_counter(), time.time()
    name = plan.run or run_name(plan.scenario)
    world_at = plan.endpoint or f"tcp/127.0.0.1:{free_port()}"
    monitor_at = f"tcp/127.0.0.1:{free_port()}"
    summary = plan.summary or plan.out.with_suffix(".json")
    logs = logs_of(plan.out)
    procs = Processes(logs)
    waits = plan.start_timeout if plan.start_timeout is not None else start_timeout(robots)
    common = ["--run", name]
    with signals_raise():
        try:
            world = procs.start(
                "world",
                [
                    "world",
                    plan.scenario,
                    *plan.scenario_args,
                    *common,
                    "--deadline",
                    "none" if math.isinf(plan.deadline) else str(plan.deadline),
                    "--start-timeout",
                    str(waits),
                    "--listen",
                    world_at,
                    "--monitors",
                    "1",
                    "--progress",
                ],
                stdout=subprocess.PIPE,
            )
            ticking: list[float] = []
            follow(world.stdout, on_progress, ticking)
            procs.start(
                "monitor",
                [
                    "monitor",
                    *common,
                    "--listen",
                    monitor_at,
                    "--connect",
                    world_at,
                    "--out",
                    str(plan.out),
                    "--summary",
                    str(summary),
                    *plan.monitor_args,
                ],
            )
            for k, args in enumerate(agent_commands(name, robots, plan.agents, [world_at, monitor_at])):
                procs.start(f"agent{k}", args)
            while world.poll() is None:
                procs.check()
                time.sleep(POLL)
            if world.returncode not in (0, Incomplete.code):
                raise procs.failure("world")
            finish(procs, plan.out)
            if procs.children["monitor"].returncode not in (0, Incomplete.code):
                raise procs.failure("monitor")
        finally:  # the monitor gets time to close its log, if it has begun one; the world to say it aborted
            begun = plan.out.exists() and plan.out.stat().st_mtime >= launched
            codes = procs.stop({"world": 2.0, "monitor": 10.0 if begun else 1.0})
    if not summary.exists():
        raise RunError(f"the monitor wrote no summary; the end of its log:\n{tail(logs / 'monitor.log')}")
    result = json.loads(summary.read_text())
    result.update(
        wall_seconds=round(time.perf_counter() - started, 3),
        startup_seconds=round(ticking[0] - started, 3) if ticking else None,  # launch to the first tick
        agent_processes=plan.agents,
        exit_codes=codes,
        logs=str(logs),
    )
    summary.write_text(json.dumps(result, indent=2) + "\n")
    if result.get("phase") != "done" or result.get("first_tick"):
        raise Incomplete(f"the run is incomplete ({result.get('reason')}); its log: {plan.out}", result)
    return result
