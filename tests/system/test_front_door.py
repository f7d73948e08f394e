"""The front door with real processes: a failed child is named fast, signals end the whole run
and leave its log readable, a run name is one world's, a late monitor says so, and a damaged log
is never called complete."""

import json
import signal
import socket
import subprocess
import threading
import time

import pytest
from conftest import Run, at_tick, processes_of, tether
from conftest import spawn as start

from tether import bus
from tether.launch import free_port

pytestmark = pytest.mark.process


def test_a_child_that_fails_is_named_at_once_with_its_own_log(tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()  # the port is in use, by something that is not zenoh
        port = taken.getsockname()[1]
        started = time.monotonic()
        proc = tether(
            "run",
            "paper",
            "--ticks",
            50,
            "--out",
            tmp_path / "x.mcap",
            "--run",
            "taken",
            "--quiet",
            "--endpoint",
            f"tcp/127.0.0.1:{port}",
            check=False,
        )
        took = time.monotonic() - started
    assert proc.returncode == 1
    assert "the world exited with code 1" in proc.stderr and "Address already in use" in proc.stderr
    died = (tmp_path / "x.logs" / "world.log").stat().st_mtime
    assert time.time() - died < took, took  # the run ended after its world, not at a start-up timeout
    assert processes_of("taken") == []


SLOW = pytest.mark.slow  # variants make reliability runs: make test keeps one case of each path


def recorded(path) -> bool:
    """Whether the log a monitor is writing holds a world state yet (in a chunk it has flushed)."""
    from tether.monitor.analysis.logfile import LogError, records

    try:
        return next(records(path, {"/world/state"}), None) is not None
    except (LogError, OSError, ValueError):
        return False  # (not begun, or its first chunk is still being written)


@pytest.mark.parametrize(
    "signum, after",
    [
        pytest.param(signal.SIGTERM, 1.5, marks=SLOW),  # (the early signal has a test of its own, below)
        (signal.SIGTERM, None),
        (signal.SIGINT, None),  # (SIGINT gives Python's handler back once there is something to stop)
        pytest.param(signal.SIGHUP, None, marks=SLOW),
    ],
    ids=["SIGTERM-at-1.5s", "SIGTERM-recording", "SIGINT-recording", "SIGHUP-recording"],
)
def test_a_signal_ends_the_whole_run_and_its_log_stays_readable(tmp_path, signum, after):
    """`after`: the signal 1.5 s after the start (in the start-up, on a loaded machine), or (None)
    once the monitor's log holds a state: mid-run, the log whole up to where the run was stopped."""
    run = f"sig{int(signum)}x{int(after or 0)}"
    out = tmp_path / "x.mcap"
    launcher = start(
        "run",
        "paper",
        "--ticks",
        4000,
        "--out",
        out,
        "--run",
        run,
        "--quiet",
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    if after is None:  # once the monitor has recorded a state (start-up takes longer on a loaded machine)
        until = time.monotonic() + 60
        while not recorded(out) and time.monotonic() < until and launcher.poll() is None:
            time.sleep(0.05)
        assert launcher.poll() is None and recorded(out), "the run ended, or recorded nothing, before the signal"
    else:
        time.sleep(after)
    launcher.send_signal(signum)
    _, err = launcher.communicate(timeout=60)
    assert launcher.returncode == 128 + signum, err[-2000:]
    assert f"interrupted by {signal.Signals(signum).name}" in err
    deadline = time.monotonic() + 5
    while processes_of(run) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert processes_of(run) == []
    if after is None:  # the monitor had begun its log: it is whole up to where the run was stopped
        shown = tether("inspect", out, "--json", check=False)
        assert shown.returncode == 3, shown.stderr
        summary = json.loads(shown.stdout)
        assert summary["phase"] == "incomplete" and summary["states"] > 0 and not summary["cut_short"]


def caught(pid: int) -> int:
    """The signals a process has a handler for (/proc/PID/status, SigCgt), as a bit mask."""
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("SigCgt:"):
            return int(line.split()[1], 16)
    return 0


@pytest.mark.parametrize("signum", [signal.SIGTERM, pytest.param(signal.SIGHUP, marks=SLOW)])
def test_a_signal_as_soon_as_the_command_can_catch_one_ends_it_with_128_plus_n(tmp_path, signum):
    """The handler is the first thing the command puts in place: a signal that comes while it
    still loads (which took 1.5 s and more on a loaded machine) ends it with 128 + N, no
    traceback and no child left behind."""
    launcher = start(
        "run", "paper", "--out", tmp_path / "x.mcap", "--run", "early", "--quiet", stderr=subprocess.PIPE, text=True
    )
    until = time.monotonic() + 30
    while not caught(launcher.pid) & (1 << (signum - 1)) and time.monotonic() < until:
        time.sleep(0.001)
    launcher.send_signal(signum)
    _, err = launcher.communicate(timeout=60)
    assert launcher.returncode == 128 + signum, err[-2000:]
    assert f"interrupted by {signal.Signals(signum).name}" in err and "Traceback" not in err
    assert processes_of("early") == []
    assert not (tmp_path / "x.logs").exists()  # it was caught before the command had loaded, let alone begun


def test_a_run_name_belongs_to_one_world(tmp_path):
    at = f"tcp/127.0.0.1:{free_port()}"
    first = start(
        "world",
        "paper",
        "--run",
        "owned",
        "--listen",
        at,
        "--start-timeout",
        30,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        with bus.open_session(bus.config(connect=[at])) as session:  # until the first world serves the run
            until = time.monotonic() + 60
            while not bus.infos(session, "owned", 1.0) and time.monotonic() < until:
                pass
        second = tether(
            "world", "paper", "--run", "owned", "--listen", "tcp/127.0.0.1:0", "--connect", at, check=False, timeout=60
        )
        assert second.returncode == 1 and "run 'owned' is already served by world" in second.stderr
        assert first.poll() is None  # the first world goes on
    finally:
        first.send_signal(signal.SIGINT)
        first.wait(30)


def test_a_late_monitor_says_from_which_tick_it_recorded(tmp_path):
    run, ticks = "late", 4000
    with Run(tmp_path, run) as r:
        world = r.world("paper", "--bound", "strict", "--ticks", ticks, progress=True)
        r.agent(None)
        at_tick(world, 100)
        threading.Thread(target=world.stdout.read, daemon=True).start()  # the pipe must not fill
        monitor = tether(
            "monitor", "--run", run, "--connect", r.world_at, "--listen", "tcp/127.0.0.1:0",
            "--out", tmp_path / "late.mcap", "--summary", tmp_path / "late.json", check=False, timeout=120,
        )  # fmt: skip
        assert world.wait(60) == 0, r.log("world")
    assert monitor.returncode == 3 and "starts at tick" in monitor.stderr, monitor.stderr
    summary = json.loads((tmp_path / "late.json").read_text())
    assert 100 <= summary["first_tick"] < ticks and summary["states_recorded"] == ticks - summary["first_tick"] + 1
    assert "first_tick" in monitor.stdout


def test_inspect_refuses_a_corrupt_log_and_flags_a_cut_one(tmp_path, paper_run):
    out = paper_run.out  # a whole log (conftest), damaged in copies
    assert tether("inspect", out).returncode == 0
    data = bytearray(out.read_bytes())
    corrupt = tmp_path / "corrupt.mcap"
    corrupt.write_bytes(bytes(data[: len(data) // 2]) + bytes(5000) + bytes(data[len(data) // 2 + 5000 :]))
    shown = tether("inspect", corrupt, check=False)
    assert shown.returncode == 1 and "corrupt" in shown.stderr and "phase" not in shown.stdout
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(bytes(data[: len(data) // 2]))
    shown = tether("inspect", cut, check=False)
    assert shown.returncode == 3 and "CUT SHORT" in shown.stdout
