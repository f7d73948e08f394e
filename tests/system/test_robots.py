"""`tether robots join|leave` against a running world (the paper's §VII), with real processes: the
world judges each request at its next tick and the command prints the decision; an agent is
killed mid-run and an adopter takes its robots, newcomers included; the monitor's summary and
`tether inspect` count every join, leave and refusal."""

import json
import signal
import subprocess

import numpy as np
import pytest
from conftest import EXAMPLES, at_tick, messages, processes_of, reap, tether
from conftest import logged as start

from tether import bus
from tether.launch import free_port
from tether.model.group import cut_vertices, present_links
from tether.scenario import from_dict, resolve
from tether.sim import simulate
from tether.wire import State, keys

pytestmark = pytest.mark.process
TICKS, RATE = 20000, 50  # the run is interrupted once the requests are in
AHEAD = np.array([np.cos(np.radians(200.0)), np.sin(np.radians(200.0))])  # open-group.toml's heading


def latest_state(world_at: str, run: str) -> State:
    """The world's state of a tick, taken from the bus."""
    with bus.open_session(bus.config("peer", [], [world_at], None)) as session:
        states = bus.subscriber(session, keys.state(run), capacity=64)
        for _ in range(500):
            sample = states.recv()
            if sample is not None:
                return State.decode(sample.payload.to_bytes())
    raise AssertionError("no state from the world")


def robots(command, *args, check=True):
    return tether("robots", command, "--timeout", 30, *args, check=check, timeout=120)


def test_robots_join_and_leave_live_from_the_command_line_while_an_agent_is_adopted(tmp_path):
    run, world_at = "live-robots", f"tcp/127.0.0.1:{free_port()}"
    scenario, out = EXAMPLES / "open-group.toml", tmp_path / "robots.mcap"
    world = start(
        tmp_path / "world.log",
        "world",
        scenario,
        "--ticks",
        TICKS,
        "--rate",
        RATE,
        "--run",
        run,
        "--listen",
        world_at,
        "--monitors",
        1,
        "--progress",
        stdout=subprocess.PIPE,
    )
    common = ["--run", run, "--listen", "tcp/127.0.0.1:0", "--connect", world_at]
    monitor = start(tmp_path / "monitor.log", "monitor", *common, "--out", out, "--summary", tmp_path / "m.json")
    first = start(tmp_path / "agent0.log", "agent", *common, "--id", "a0")  # every robot, newcomers too
    adopter = start(tmp_path / "agent1.log", "agent", *common, "--id", "a1", "--adopt")
    via = ["--run", run, "--connect", world_at]
    try:
        at_tick(world, 100)  # the scenario's own joins and leaves are done
        first.send_signal(signal.SIGKILL)  # the adopter takes every robot, and the newcomers after
        assert first.wait(10) == -signal.SIGKILL
        state = latest_state(world_at, run)
        members = np.flatnonzero(state.present)
        # Each newcomer is put ahead of a member on the group's way, so that the group comes over
        # it while a `tether robots` process starts (beside it, a loaded machine saw it left behind).
        near = state.positions[members[-1]] + 1.0 * AHEAD  # 1 unit from the last newcomer
        shown = robots("join", *via, "--id", "cli1", "--", *near.tolist()).stdout
        assert shown.startswith("robot 11 joined at") and "(11 robots in the group)" in shown, shown
        state = latest_state(world_at, run)
        shown = robots("join", *via, "--", *(state.positions[0] + 2.0 * AHEAD).tolist()).stdout
        assert shown.startswith("robot 12 joined at"), shown
        far = robots("join", *via, "--", 500.0, 500.0, check=False)
        assert far.returncode == 1 and "join refused at tick" in far.stderr and "(out_of_range)" in far.stderr
        for index, reason in ((0, "leader"), (999, "unknown_robot")):
            refused = robots("leave", *via, index, check=False)
            assert refused.returncode == 1 and f"({reason})" in refused.stderr, refused.stderr
        state = latest_state(world_at, run)
        pairs = present_links(state.positions, state.present, 13.0)
        cuts = set(cut_vertices(len(state.positions), pairs, np.flatnonzero(state.present)).tolist())
        leaving = next(r for r in np.flatnonzero(state.present)[::-1] if r not in cuts and r != state.leader)
        left = robots("leave", *via, int(leaving), check=False)  # (its links may change before its tick)
        assert left.returncode == 0 or "(cut_vertex)" in left.stderr, left.stderr
        world.send_signal(signal.SIGINT)  # the world ends the run (aborted), its monitor records the end
        for _ in world.stdout:
            pass
        assert world.wait(60) == 3 and monitor.wait(60) == 3 and adopter.wait(60) == 0
    finally:
        reap(world, monitor, first, adopter)
    summary = json.loads((tmp_path / "m.json").read_text())
    live = [g for g in summary["group_changes"] if g["source"] != "scenario"]
    assert [(g["kind"], g["applied"]) for g in live][:2] == [("join", True), ("join", True)]
    assert live[0]["source"] == "cli1" and summary["robots_start"] == 8
    gone = int(left.returncode == 0)
    assert summary["joins"] == 5 and summary["leaves"] == 1 + gone and summary["robots_end"] == 12 - gone
    refused = dict(summary["refusals"])
    assert refused.pop("cut_vertex", 0) == 1 - gone
    assert refused == {"departed": 1, "leader": 2, "out_of_range": 2, "unknown_robot": 2}
    assert summary["disconnected_ticks"] == 0 and summary["violations"] == 0
    # (the killed agent's last commands may come after its claims ended: not its claimant's any more)
    assert set(summary["rejected_by_reason"]) <= {"not-claimant", "wrong-tick"}, summary["rejected_by_reason"]
    shown = tether("inspect", out, check=False).stdout  # (exit 3: the run was interrupted)
    assert f"robots start, end    8, {12 - gone}: 5 joined, {1 + gone} left" in shown, shown
    stats = {s.agent: list(s.robots) for s in messages(out, "/agents/stats")}
    assert set(stats) == {"a1"} and "r011" in stats["a1"]  # the adopter steers the killed agent's and the newcomers
    assert processes_of(run) == []


def crew_of(folder, run: str, world_at: str, out, *world_args, rate=()):
    """A world (with --progress on its stdout), its monitor recording `out` and one agent of
    every robot, newcomers too, their logs in `folder`."""
    folder.mkdir()
    world = start(
        folder / "world.log",
        "world",
        *world_args,
        *rate,
        "--listen",
        world_at,
        "--monitors",
        1,
        "--progress",
        stdout=subprocess.PIPE,
    )
    common = ["--run", run, "--listen", "tcp/127.0.0.1:0", "--connect", world_at, "--orphan-timeout", 1]
    monitor = start(folder / "monitor.log", "monitor", *common, "--out", out)
    agent = start(folder / "agent.log", "agent", *common)  # every robot, newcomers too
    return world, monitor, agent


def resumed(folder, run: str, first, second, reference):
    """A world resumed from the log `first` runs to its end, recorded in `second`; every state of
    both logs is the library run's (`reference`: positions per tick; departed robots NaN).
    Returns both logs' states."""
    world, monitor, agent = crew_of(folder, run, f"tcp/127.0.0.1:{free_port()}", second, "--resume", first)
    try:
        for _ in world.stdout:
            pass
        assert world.wait(120) == 0 and monitor.wait(60) == 0 and agent.wait(30) == 0
    finally:
        reap(world, monitor, agent)
    a, b = messages(first, "/world/state"), messages(second, "/world/state")
    for s in a + b:
        logged = np.reshape(s.positions, (-1, s.dim)).copy()
        logged[list(s.departed)] = np.nan
        np.testing.assert_array_equal(logged, reference[s.tick][: len(logged)])
    return a, b


def test_a_world_killed_between_joins_and_leaves_resumes_as_the_library_run(tmp_path):
    """examples/scenarios/open-group.toml's world killed with SIGKILL after its first joins and
    resumed from its monitor's log (`tether world --resume`): the newcomers' rows, their keys and
    claims come back, the later leave and join apply at their ticks, and every state of both logs
    is `tether sim`'s, bit for bit."""
    scenario = EXAMPLES / "open-group.toml"
    reference = simulate(resolve(str(scenario)), keep_positions=True).positions
    run, first, second = "resume-open", tmp_path / "first.mcap", tmp_path / "second.mcap"
    world_at = f"tcp/127.0.0.1:{free_port()}"
    world, monitor, agent = crew_of(tmp_path / "a", run, world_at, first, scenario, "--run", run, rate=("--rate", 10))
    try:
        killed = at_tick(world, 20)
        world.send_signal(signal.SIGKILL)
        assert world.wait(10) == -signal.SIGKILL and monitor.wait(30) == 3 and agent.wait(30) == 0
    finally:
        reap(world, monitor, agent)
    assert killed < 40, "the leave of tick 40 came before the kill"
    a, b = resumed(tmp_path / "b", run, first, second, reference)
    assert a[-1].tick >= 10 and b[0].tick == a[-1].tick and b[-1].tick == 120
    changes = [(g.tick, g.request, g.applied) for g in messages(second, "/world/group")]
    assert (40, "leave", True) in changes and (60, "join", True) in changes
    assert len(b[-1].positions) // 2 == 11 and list(b[-1].departed) == [7]


def test_a_live_join_before_the_kill_is_in_the_resumed_run(tmp_path):
    """A newcomer that came live (`tether robots join`, not the scenario) before the world was
    killed with SIGKILL: the world resumed from its monitor's log has its row, key and claim, the
    scenario's later joins and leaves apply at their ticks after it, and every state of both logs
    is `tether sim`'s with that join scheduled at the tick the world applied it."""
    scenario = EXAMPLES / "open-group.toml"
    run, first, second = "resume-live", tmp_path / "first.mcap", tmp_path / "second.mcap"
    world_at = f"tcp/127.0.0.1:{free_port()}"
    world, monitor, agent = crew_of(tmp_path / "a", run, world_at, first, scenario, "--run", run, rate=("--rate", 4))
    try:
        at_tick(world, 12)  # the scenario's newcomers 8 and 9 are in (tick 10)
        near = latest_state(world_at, run).positions[8] + [1.5, 0.5]
        shown = robots("join", "--run", run, "--connect", world_at, "--id", "cli", "--", *near.tolist()).stdout
        assert shown.startswith("robot 10 joined at"), shown
        joined = int(shown.split("from tick ")[1].split()[0])
        killed = at_tick(world, joined + 2)
        world.send_signal(signal.SIGKILL)
        assert world.wait(10) == -signal.SIGKILL and monitor.wait(30) == 3 and agent.wait(30) == 0
    finally:
        reap(world, monitor, agent)
    data = resolve(str(scenario)).to_dict()
    data["join"].append({"tick": joined, "positions": [near.tolist()]})  # (after the scenario's of tick 10)
    reference = simulate(from_dict(data), keep_positions=True).positions
    a, b = resumed(tmp_path / "b", run, first, second, reference)
    assert a[-1].tick >= joined and b[0].tick == a[-1].tick >= killed - 1 and b[-1].tick == 120
    live = [(g.tick, g.request, g.applied, g.robot) for g in messages(first, "/world/group") if g.source == "cli"]
    assert live == [(joined, "join", True, 10)]
    later = {(g.tick, g.request, g.applied) for g in messages(second, "/world/group")}
    assert {c for c in [(40, "leave", True), (60, "join", True)] if c[0] > b[0].tick} <= later
    assert not any(g.source == "cli" for g in messages(second, "/world/group"))  # (not applied again)
    assert len(b[-1].positions) // 2 == 12 and list(b[-1].departed) == [7]
