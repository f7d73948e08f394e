"""Crashes with real processes (the reliability issue): a world killed with SIGKILL mid-run and
resumed from its monitor's log (`tether world --resume`), whose continued run is the
uninterrupted one bit for bit; bad logs refused with one line; and a monitor killed mid-run and
started again with the same command line, which writes the next segment of the log and states
the gap, as `tether inspect` does on either log and on both.

With TETHER_RELIABILITY set, one JSON line per fault class is appended to that file:
{"test", "class", "tried", "rejected": {}, "lost"}. world-crash-resume: tried = the ticks the
resumed world served, lost = those of them not recorded or not bit for bit the library's, plus
the ticks of the crashed run's log not the library's. monitor-crash-restart: tried = the ticks of
the run, lost = the ticks that no log holds outside the gap the new segment states, the ticks
recorded off the library's, and a stated gap that is not the one missing."""

import json
import os
import signal
import time
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest
from conftest import Run, at_tick, messages, processes_of, tether

from tether import bus
from tether.monitor.analysis.inspect import targets
from tether.monitor.analysis.logfile import records
from tether.monitor.live.handler import Monitor
from tether.monitor.log import tether_pb2 as pb
from tether.monitor.log.recorder import Recorder
from tether.monitor.log.runinfo import metadata
from tether.monitor.log.scene import Scene
from tether.scenario import resolve
from tether.sim import simulate
from tether.wire import RunInfo, Target, keys

pytestmark = pytest.mark.process
TICKS, KILL_AT = 400, 150
RATE = 100  # ticks per second of the run to crash: its progress lines (every 0.5 s) land well before the end


def report(row: dict) -> None:
    path = os.environ.get("TETHER_RELIABILITY")
    if path:
        with open(path, "a") as f:
            f.write(json.dumps({"test": "test_resume", **row}) + "\n")


def states(path) -> tuple[list[int], np.ndarray]:
    """The ticks and positions of every /world/state a log holds (read verified, cut short or not)."""
    found = [pb.WorldState.FromString(m.data) for _, m in records(path, {"/world/state"})]
    return [s.tick for s in found], np.array([np.reshape(s.positions, (-1, s.dim)) for s in found])


def logged_at(log: Path, text: str) -> float:
    """The time (epoch seconds) of the first line of a process's log that holds `text`."""
    for line in log.read_text().splitlines():
        if text in line:
            return datetime.strptime(line[:23], "%Y-%m-%d %H:%M:%S,%f").timestamp()
    raise AssertionError(f"{log.name} never said {text!r}:\n{log.read_text()[-2000:]}")


def crash(folder: Path, target: list | None = None) -> tuple[Path, str, int]:
    """A run whose world was killed with SIGKILL at about tick KILL_AT, after a live target (put on
    the bus as a viewer's monitor forwards one) if `target`: its monitor's log (closed by the
    monitor once the world was gone for a second), the run's name and the tick of the kill."""
    run = f"crash{os.getpid() % 10000}{'t' if target else ''}"
    first = folder / "first.mcap"
    with Run(folder, run) as r:
        world = r.world("paper", "--ticks", TICKS, "--monitors", 1, "--rate", RATE, progress=True)
        monitor = r.monitor("--out", first, "--orphan-timeout", 1)
        crew = r.agents("0-15", "16-31", extra=("--orphan-timeout", 1))
        if target is not None:
            at_tick(world, KILL_AT // 3)
            with bus.open_session(bus.config("peer", [], [r.world_at])) as session:
                bus.publisher(session, keys.target(run, "tester")).put(Target(np.array(target), "test").encode())
                time.sleep(0.5)
        killed = at_tick(world, KILL_AT)
        world.send_signal(signal.SIGKILL)
        assert world.wait(10) == -signal.SIGKILL
        assert monitor.wait(30) == 3, r.log("monitor")  # the log holds no final status: incomplete
        assert all(a.wait(30) == 0 for a in crew)
    assert killed < TICKS - 50, "the run was nearly over before the kill"
    return first, run, killed


@pytest.fixture(scope="module")
def crashed(tmp_path_factory):
    return crash(tmp_path_factory.mktemp("crash"))


@pytest.fixture(scope="module")
def crashed_live(tmp_path_factory):
    return crash(tmp_path_factory.mktemp("crashlive"), target=[30.0, 40.0])


@pytest.mark.parametrize(
    "case", ["crashed", pytest.param("crashed_live", marks=pytest.mark.slow)], ids=["course", "live-target"]
)
def test_a_killed_world_resumes_from_its_monitor_s_log_and_the_run_is_the_uninterrupted_one(request, tmp_path, case):
    """The reference is the library's run of the paper scenario; after a live target, with that
    target scheduled at the tick the world applied it (what `--replay-targets` does)."""
    first, run, killed = request.getfixturevalue(case)
    applied = targets(first)
    assert len(applied) == (case == "crashed_live")
    scenario = resolve("paper", **({"targets": applied} if applied else {}))
    reference = simulate(scenario, ticks=TICKS, keep_positions=True).positions
    before_ticks, before = states(first)
    resume_tick = before_ticks[-1]
    second, world_log = tmp_path / "second.mcap", tmp_path / "world.log"
    launched = time.time()
    with Run(tmp_path, run) as r:
        world = r.start("world", "world", "--resume", first, "--listen", r.world_at, "--monitors", 1,
                        "--summary", tmp_path / "world.json")  # fmt: skip
        monitor = r.monitor("--out", second, "--summary", tmp_path / "monitor.json")
        crew = r.agents("0-15", "16-31")
        assert world.wait(60) == 0, r.log("world")
        assert monitor.wait(30) == 0, r.log("monitor")
        assert all(a.wait(30) == 0 for a in crew)
    after_ticks, after = states(second)
    summary = json.loads((tmp_path / "world.json").read_text())
    read = summary["resumed"]["read_seconds"]
    read_at, ready = logged_at(world_log, "s: run"), logged_at(world_log, f"of {TICKS} from")
    going = logged_at(world_log, "live controller; starting")
    print(
        f"\nworld killed at tick {killed} or a little after; resumed at tick {resume_tick}: {read_at - launched:.2f} s"
        f" from launch to the log read (reading: {read:.3f} s), {ready - launched:.2f} s to serving tick "
        f"{resume_tick} (its session open, no other world), {going - launched:.2f} s to its first step (every"
        f" agent joined); ticks {after_ticks[0]}..{after_ticks[-1]} compared"
    )
    expected = range(resume_tick, TICKS + 1)
    got = {t: after[k] for k, t in enumerate(after_ticks)}
    off = [t for t in expected if t not in got or got[t].tobytes() != reference[t].tobytes()]
    earlier_off = [t for k, t in enumerate(before_ticks) if before[k].tobytes() != reference[t].tobytes()]
    report(
        {
            "class": "world-crash-resume" + ("-live-target" if applied else ""),
            "tried": len(expected),
            "rejected": {},
            "lost": len(off) + len(earlier_off) + len(set(after_ticks) - set(expected)),
        }
    )
    assert before_ticks == list(range(resume_tick + 1)) and not earlier_off
    assert summary["phase"] == "done" and summary["resumed"]["tick"] == resume_tick and summary["held_steps"] == 0
    assert after_ticks == list(expected) and not off, f"ticks missing or off the library's: {off[:10]}"
    monitor_summary = json.loads((tmp_path / "monitor.json").read_text())
    assert monitor_summary["resumed"]["tick"] == resume_tick and monitor_summary["violations"] == 0
    shown = tether("inspect", first, second)
    assert "gaps                 none" in shown.stdout and "whole                yes" in shown.stdout
    assert f"RESUMED: the world took the run up at tick {resume_tick}" in tether("inspect", second).stdout
    assert processes_of(run) == []


def test_a_log_to_resume_from_that_will_not_do_is_refused_in_one_line(tmp_path, crashed):
    first, run, _ = crashed
    data = first.read_bytes()
    (tmp_path / "corrupt.mcap").write_bytes(data[: len(data) // 2] + bytes(4000) + data[len(data) // 2 + 4000 :])
    (tmp_path / "head.mcap").write_bytes(data[:60])
    scenario = resolve("paper", ticks=TICKS)
    info = RunInfo(run, 32, 2, TICKS, 0, scenario.params.to_dict(), scenario.to_dict())
    empty = Recorder(tmp_path / "empty.mcap", Scene(scenario.params.d_max, Monitor(info).rids))
    for name, record in metadata(info, {}).items():
        empty.metadata(name, record)
    empty.close()
    cases = [
        (("--resume", tmp_path / "corrupt.mcap"), "is corrupt"),
        (("--resume", tmp_path / "head.mcap"), "has no run metadata"),
        (("--resume", tmp_path / "empty.mcap"), "holds no world state: there is no complete tick to resume from"),
        (("deadlock", "--resume", first), "it is scenario 'deadlock', the log's is 'paper'"),
        (("paper", "--bound", "strict", "--resume", first), "field 'params.bound' is 'strict' here, 'corner'"),
        (("--noise-seed", 3, "--resume", first), "option --noise-seed: is 3; the run of"),
    ]
    for args, said in cases:
        shown = tether("world", *args, "--listen", "tcp/127.0.0.1:0", check=False, timeout=60)
        errors = [line for line in shown.stderr.splitlines() if line.startswith("error:")]
        assert shown.returncode == 1 and len(errors) == 1 and said in errors[0], (args, shown.stderr[-2000:])
    same = tether(
        "world",
        "paper",
        "--ticks",
        TICKS,
        "--resume",
        first,
        "--start-timeout",
        0.5,
        "--listen",
        "tcp/127.0.0.1:0",
        check=False,
        timeout=60,
    )
    assert "resumes at tick" in same.stderr  # the same scenario again: accepted (and no agent came: held still)


def test_a_killed_monitor_started_again_writes_the_next_segment_and_states_the_gap(tmp_path):
    ticks, rate = 900, 50  # 15 s after the kill for the next monitor's start-up (seen > 9 s at load 13)
    run, out = f"segment{os.getpid() % 10000}", tmp_path / "x.mcap"
    with Run(tmp_path, run) as r:
        world = r.world("paper", "--ticks", ticks, "--rate", rate, "--monitors", 1, progress=True)
        crew = r.agents("0-15", "16-31")  # (on the world's endpoint only: the monitors come and go)
        first = r.monitor("--out", out, "--summary", tmp_path / "x.json", log="monitor1")
        at_tick(world, KILL_AT)
        first.send_signal(signal.SIGKILL)
        assert first.wait(10) == -signal.SIGKILL
        second = r.monitor("--out", out, "--summary", tmp_path / "x.json", log="monitor2")
        for _ in world.stdout:  # the pipe must not fill
            pass
        assert world.wait(60) == 0, r.log("world")
        assert second.wait(30) == 3, r.log("monitor2")  # the gap: the log is not the whole run
        assert all(a.wait(30) == 0 for a in crew)
    reference = simulate(resolve("paper"), ticks=ticks, keep_positions=True).positions
    segment = tmp_path / "x.1.mcap"
    (a, pa), (b, pb_) = states(out), states(segment)
    assert not (tmp_path / "x.json").exists()  # the killed monitor wrote none; the next one's is its segment's
    summary = json.loads((tmp_path / "x.1.json").read_text())
    last, resumed = a[-1], b[0]
    stated = summary["segment"]
    print(f"monitor killed: x.mcap holds ticks 0..{last}, x.1.mcap ticks {resumed}..{b[-1]}; gap {stated['gap']}")
    missing = set(range(ticks + 1)) - set(a) - set(b)
    declared = set(range(stated["gap"][0], stated["gap"][1] + 1)) if stated["gap"] else set()
    off = sum(p.tobytes() != reference[t].tobytes() for t, p in [*zip(a, pa), *zip(b, pb_)])
    report(
        {
            "class": "monitor-crash-restart",
            "tried": ticks + 1,
            "rejected": {},
            "lost": len(missing - declared) + off + int(missing != declared),
        }
    )
    assert a == list(range(last + 1)) and b == list(range(resumed, ticks + 1))
    assert off == 0 and missing == declared == set(range(last + 1, resumed)) and resumed > last + 1
    assert stated == {
        "index": 1,
        "previous": "x.mcap",
        "previous_last_tick": last,
        "first": "x.mcap",
        "gap": [last + 1, resumed - 1],
    }
    assert summary["mcap"] == str(segment) and summary["first_tick"] == resumed and summary["phase"] == "done"
    events = [m.message for m in messages(segment, "/monitor/events")]
    gap = f"ticks {last + 1}..{resumed - 1} were not recorded"
    assert f"recording resumed at tick {resumed} after a gap since tick {last}: {gap}" in "\n".join(events)
    later = tether("inspect", segment, check=False)  # the segment alone does not hold the run from tick 0
    assert later.returncode == 3 and "NOT WHOLE: it is segment 1 of the run's log" in later.stdout
    assert f"SEGMENT 1: continues x.mcap (which ends at tick {last}) from tick {resumed}: {gap}" in later.stdout
    earlier = tether("inspect", out, check=False)
    assert earlier.returncode == 3 and f"CONTINUED by x.1.mcap from tick {resumed}: {gap}" in earlier.stdout
    both = tether("inspect", out, segment, check=False)
    assert both.returncode == 3 and f"gaps                 {last + 1}..{resumed - 1}" in both.stdout
    assert json.loads(tether("inspect", out, segment, "--json", check=False).stdout)["gaps"] == [
        [last + 1, resumed - 1]
    ]
    assert "starts at tick" in (tmp_path / "monitor2.log").read_text()
    assert processes_of(run) == []
