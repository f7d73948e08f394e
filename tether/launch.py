"""`tether run`: the world, K agents and the monitor as separate OS processes on loopback
(zenoh peer mode, multicast scouting off, explicit endpoints), stopped cleanly at the end."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from tether.errors import RunError


@dataclass(frozen=True)
class Plan:
    scenario: str = "paper"
    agents: int = 2
    ticks: int | None = None
    seed: int | None = None
    out: Path = Path("runs/paper.mcap")
    summary: Path | None = None
    endpoint: str | None = None
    deadline: float = 1.0
    start_timeout: float | None = None  # None: 60 s plus 50 ms a robot (zenoh declarations cost more with N)
    run: str | None = None
    scenario_args: tuple[str, ...] = field(default_factory=tuple)
    mirror: bool = True  # record options of the monitor (see `tether monitor --help`)
    every: int = 1
    ranges: bool = False
    lambda2_every: int = 0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def blocks(robots: int, parts: int) -> list[str]:
    """Split robots 0..robots-1 into `parts` contiguous ranges, as `--robots` specs."""
    edges = [round(k * robots / parts) for k in range(parts + 1)]
    return [f"{a}-{b - 1}" for a, b in zip(edges, edges[1:]) if b > a]


def parse_robots(spec: str) -> list[int]:
    """'0-15,20,22-23' -> [0, ..., 15, 20, 22, 23]."""
    robots: list[int] = []
    for part in filter(None, (p.strip() for p in spec.split(","))):
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
        if not m:
            raise RunError(f"bad robot range {part!r}: use forms like 0-15,20")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi < lo:
            raise RunError(f"bad robot range {part!r}: end before start")
        robots.extend(range(lo, hi + 1))
    return robots


def run_name(scenario: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9_-]", "-", Path(scenario).stem)[:40] or "run"
    return f"{stem}-{os.getpid()}"


class Processes:
    """Children of one run, each logging to its own file."""

    def __init__(self, logs: Path):
        self.logs = logs
        logs.mkdir(parents=True, exist_ok=True)
        self.children: dict[str, subprocess.Popen] = {}

    def start(self, name: str, args: list[str], stdout=None) -> subprocess.Popen:
        log = open(self.logs / f"{name}.log", "wb")
        child = subprocess.Popen(
            [sys.executable, "-m", "tether", *args], stdout=stdout or log, stderr=log, stdin=subprocess.DEVNULL
        )
        log.close()
        self.children[name] = child
        return child

    def wait(self, name: str, timeout: float) -> int | None:
        try:
            return self.children[name].wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, grace: float = 5.0) -> dict[str, int]:
        """Interrupt whatever still runs, then kill what ignores it; every child is reaped."""
        for child in self.children.values():
            if child.poll() is None:
                child.send_signal(signal.SIGINT)
        until = time.monotonic() + grace
        for child in self.children.values():
            try:
                child.wait(max(0.1, until - time.monotonic()))
            except subprocess.TimeoutExpired:
                child.kill()
                child.wait()
        return {name: child.returncode for name, child in self.children.items()}


def wait_while_growing(procs: Processes, name: str, log: Path, stall: float) -> bool:
    """Wait for a child that is still working through a backlog: as long as its log file keeps
    growing; False if it neither grew nor exited for `stall` seconds."""
    size, since = -1, time.monotonic()
    while procs.wait(name, 1.0) is None:
        now = log.stat().st_size if log.exists() else 0
        if now != size:
            size, since = now, time.monotonic()
        elif time.monotonic() - since > stall:
            return False
    return True


def follow_progress(stream, on_progress: Callable[[int, int, float], None]) -> threading.Thread:
    def pump():
        for line in stream:
            parts = line.split()
            if len(parts) == 4 and parts[0] == b"progress":
                on_progress(int(parts[1]), int(parts[2]), float(parts[3]))

    thread = threading.Thread(target=pump, daemon=True)
    thread.start()
    return thread


def run(plan: Plan, robots: int, on_progress: Callable[[int, int, float], None] | None = None) -> dict:
    """Run the scenario end to end; returns the summary (also written to plan.summary)."""
    started = time.perf_counter()
    name = plan.run or run_name(plan.scenario)
    world_at = plan.endpoint or f"tcp/127.0.0.1:{free_port()}"
    monitor_at = f"tcp/127.0.0.1:{free_port()}"
    summary = plan.summary or plan.out.with_suffix(".json")
    logs = plan.out.parent / f"{plan.out.stem}.logs"
    procs = Processes(logs)
    common = ["--run", name]
    start_timeout = plan.start_timeout if plan.start_timeout is not None else 60.0 + 0.05 * robots
    timing = ["--deadline", str(plan.deadline), "--start-timeout", str(start_timeout)]
    scenario = [plan.scenario, *plan.scenario_args]
    if plan.ticks is not None:
        scenario += ["--ticks", str(plan.ticks)]
    if plan.seed is not None:
        scenario += ["--seed", str(plan.seed)]
    try:
        world = procs.start(
            "world",
            ["world", *scenario, *common, *timing, "--listen", world_at, "--monitors", "1", "--progress"],
            stdout=subprocess.PIPE,
        )
        if on_progress is not None:
            follow_progress(world.stdout, on_progress)
        recording = [
            "--mirror" if plan.mirror else "--no-mirror",
            "--every",
            str(plan.every),
            "--ranges" if plan.ranges else "--no-ranges",
            "--lambda2-every",
            str(plan.lambda2_every),
        ]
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
                *recording,
            ],
        )
        for k, spec in enumerate(blocks(robots, plan.agents)):
            procs.start(
                f"agent{k}",
                [
                    "agent",
                    *common,
                    "--robots",
                    spec,
                    "--listen",
                    "tcp/127.0.0.1:0",
                    "--connect",
                    world_at,
                    "--connect",
                    monitor_at,
                ],
            )
        while procs.wait("world", 0.5) is None:
            if procs.children["monitor"].poll() not in (None, 0):
                raise RunError(f"the monitor failed; see {logs}/monitor.log")
        if not wait_while_growing(procs, "monitor", plan.out, stall=30.0):
            raise RunError(f"the monitor stopped recording and did not finish; see {logs}/monitor.log")
    finally:
        codes = procs.stop()
    if codes.get("world") != 0:
        raise RunError(f"the world exited with code {codes.get('world')}; see {logs}/world.log")
    if not summary.exists():
        raise RunError(f"the monitor wrote no summary; see {logs}/monitor.log")
    result = json.loads(summary.read_text())
    result.update(
        wall_seconds=round(time.perf_counter() - started, 3),
        agent_processes=plan.agents,
        exit_codes=codes,
        logs=str(logs),
    )
    summary.write_text(json.dumps(result, indent=2) + "\n")
    if result.get("phase") != "done":
        raise RunError(f"the monitor's log of the run is incomplete ({result.get('reason')}); see {logs}")
    return result
