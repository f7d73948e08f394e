"""The live view with real processes and a plain Foxglove WebSocket client: the log's channels
served as the run goes, a late viewer sent the scene at once, a target published by the viewer
applied at the next tick (and a bad one refused), and the run replayed from its log bit for bit."""

import json
import math
import subprocess
import time

import numpy as np
import pytest
from conftest import ROOT, positions, processes_of, spawn, tether
from foxglove_ws import Client, Stalled, decoder

from tether.launch import free_port

pytestmark = pytest.mark.process
LIVE = {"/scene", "/monitor/connectivity", "/monitor/events", "/monitor/violations", "/world/state"}
TICKS, AFTER = 1000, 150  # the run, and the ticks the leader is watched for after its new target
SCENARIO = ["paper", "--bound", "corner-all", "--ticks", TICKS, "--every", 100 * TICKS]  # /scene: tick 0's alone


def start(*args):
    return spawn(*args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def leader_of(state) -> np.ndarray:
    return np.reshape(state.positions, (-1, state.dim))[state.leader]


def test_a_viewer_watches_a_run_live_and_sets_the_leader_s_target(tmp_path):
    port, out = free_port(), tmp_path / "live.mcap"
    run = start("run", *SCENARIO, "--live", port, "--out", out, "--run", "live1", "--quiet")
    try:
        viewer = Client.when_up(f"ws://127.0.0.1:{port}")
        assert "clientPublish" in viewer.server_info["capabilities"]
        assert viewer.server_info["supportedEncodings"] == ["json"]
        channels = viewer.wait_channels(LIVE | {"/world/target"})
        assert {c["schemaName"] for c in channels.values()} >= {
            "foxglove.SceneUpdate",
            "foxglove.Log",
            "tether.Connectivity",
            "tether.WorldState",
        }
        assert not {c["topic"] for c in viewer.channels.values()} & {"/robots/readings", "/robots/commands"}
        decode = {topic: decoder(channel).FromString for topic, channel in channels.items()}

        # a late viewer: /scene has a full frame at tick 0 only (--every), and it gets one at once;
        # before it, at most the changes of one tick whose write was under way as it subscribed
        def full(payload: bytes) -> bool:
            return any(e.id == "robots" and len(e.spheres) == 31 for e in decode["/scene"](payload).entities)

        viewer.subscribe(["/monitor/connectivity"])
        viewer.messages(lambda got: any(decode[t](p).tick >= 1 for t, _, p in got))  # the run is past tick 0
        viewer.subscribe(["/scene"])
        started = time.monotonic()
        frames = viewer.messages(lambda got: any(t == "/scene" and full(p) for t, _, p in got), timeout=5)
        assert time.monotonic() - started < 3
        changes = [at for t, at, _ in frames[:-1] if t == "/scene"]
        assert len(set(changes)) <= 1, changes

        viewer.subscribe(["/world/state", "/world/target"])
        rows = viewer.messages(lambda got: sum(t == "/monitor/connectivity" for t, *_ in got) >= 20)
        ticks = [decode[t](p).tick for t, _, p in rows if t == "/monitor/connectivity"]
        assert ticks == sorted(ticks) and ticks[-1] > ticks[0]  # the run goes on

        target = viewer.advertise("/leader/target", "json", "geometry_msgs/PointStamped")
        bad = [{"target": [1.0, 2.0, 3.0]}, {"x": math.nan, "y": 0.0}, {"point": {"x": 1000.0, "y": 0.0, "z": 0.0}}]
        for message in bad:  # wrong dimension, NaN, outside the arena
            viewer.publish(target, json.dumps(message).encode())
        goal = [-40.0, 80.0]
        viewer.publish(
            target,
            json.dumps({"header": {"frame_id": "world"}, "point": {"x": goal[0], "y": goal[1], "z": 0.0}}).encode(),
        )
        changes = [
            decode["/world/target"](p)
            for t, _, p in viewer.messages(lambda got: sum(t == "/world/target" for t, *_ in got) >= 4, timeout=15)
            if t == "/world/target"
        ]
        refused, [applied] = [c for c in changes if not c.accepted], [c for c in changes if c.accepted]
        assert [c.reason for c in refused] == [
            "a target in a 2D run is 2 numbers, got 3",
            "a target must be finite, got [nan, 0.0]",
            "target [1000.0, 0.0] is outside the arena [[-60.0, 180.0], [-60.0, 120.0]]",
        ]
        assert list(applied.target) == goal and applied.source.endswith("viewer " + applied.source.split()[-1])
        print(f"target applied at tick {applied.tick} of {TICKS}")
        assert applied.tick + AFTER < TICKS, f"the target came at tick {applied.tick}: too late to watch the leader"
        states = [
            decode["/world/state"](p)
            for t, _, p in viewer.messages(
                lambda got: (
                    sum(t == "/world/state" and decode[t](got[-1][2]).tick > applied.tick + AFTER for t, *_ in got[-1:])
                    > 0
                ),
                timeout=30,
            )
            if t == "/world/state"
        ]
        before = [s for s in states if s.tick < applied.tick]
        after = [s for s in states if s.tick >= applied.tick]
        assert all(not s.target for s in before) and all(list(s.target) == goal for s in after)
        moved = leader_of(after[-1]) - leader_of(after[0])
        toward = np.subtract(goal, leader_of(after[0]))
        assert moved @ toward / (np.linalg.norm(moved) * np.linalg.norm(toward)) > 0.9  # it heads for the goal
        viewer.close()
        _, err = run.communicate(timeout=120)
        assert run.returncode == 0, err[-2000:]
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    summary = json.loads(out.with_suffix(".json").read_text())
    assert [t["accepted"] for t in summary["targets"]] == [False, False, False, True]

    # the log holds the target changes: a replay of them gives the same trajectory, bit for bit
    again = tmp_path / "replay.mcap"
    tether("run", *SCENARIO, "--replay-targets", out, "--out", again, "--run", "replay1", "--quiet")
    live_positions, live_ticks = positions(out)
    replay_positions, replay_ticks = positions(again)
    assert live_ticks == replay_ticks == list(range(TICKS + 1))
    np.testing.assert_array_equal(live_positions, replay_positions)
    assert processes_of("live1") == processes_of("replay1") == []


def test_a_viewer_that_reads_nothing_does_not_stall_the_run(tmp_path):
    port, out = free_port(), tmp_path / "stalled.mcap"
    run = start("run", "paper", "--ticks", 1500, "--live", port, "--out", out, "--run", "stall1", "--quiet", "--ranges")
    try:
        viewer = Client.when_up(f"ws://127.0.0.1:{port}")
        ids = [c["id"] for c in viewer.wait_channels(LIVE).values()]
        viewer.close()
        stalled = Stalled("127.0.0.1", port, ids)  # subscribed to everything, never reads
        _, err = run.communicate(timeout=120)
        stalled.close()
        assert run.returncode == 0, err[-2000:]
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["phase"] == "done" and summary["states_recorded"] == 1501 and summary["held_steps"] == 0


def test_nothing_listens_unless_asked(paper_run):
    monitor_log = paper_run.out.with_suffix(".logs").joinpath("monitor.log").read_text()  # a run without --live
    assert "live view" not in monitor_log
    shown = tether("run", "paper", "--ticks", 5, "--live", "nowhere:x", check=False)
    assert shown.returncode == 1 and "option --live" in shown.stderr


def test_a_viewer_of_the_original_subprotocol_watches_a_run_and_sets_the_target(tmp_path, ws_protocol):
    """Lichtblick's and older Foxglove builds' subprotocol, `foxglove.websocket.v1`, through the
    `@foxglove/ws-protocol` client library from npm on node 20: it is served on the live port
    beside `foxglove.sdk.v1`, sees the ticks go by, and its target is applied."""
    import base64
    import signal

    from tether.monitor.log import tether_pb2 as pb

    port, out = free_port(), tmp_path / "legacy.mcap"
    run = start("run", "paper", "--ticks", 20000, "--every", 1000, "--live", port, "--out", out, "--run", "legacy1")
    try:
        Client.when_up(f"ws://127.0.0.1:{port}").close()
        viewer = subprocess.run(
            [
                "node",
                "--experimental-websocket",
                str(ROOT / "tests" / "system" / "legacy_viewer.cjs"),
                f"ws://127.0.0.1:{port}",
                str(ws_protocol),
                "-40",
                "80",
            ],
            capture_output=True,
            text=True,
            timeout=90,
        )
        said = [json.loads(line) for line in viewer.stdout.splitlines()]
        assert viewer.returncode == 0, (said, viewer.stderr[-2000:])
        assert said[0] == {"subprotocol": "foxglove.websocket.v1"}
        assert said[1]["serverInfo"] == "tether legacy1" and "clientPublish" in said[1]["capabilities"]
        assert {"ticks": 5} in said
        change = pb.TargetChange.FromString(base64.b64decode(said[-1]["targetChange"]))
        assert change.accepted and list(change.target) == [-40.0, 80.0] and " viewer " in change.source
    finally:
        run.send_signal(signal.SIGINT)
        _, err = run.communicate(timeout=60)
    assert run.returncode == 130, err[-2000:]
    assert processes_of("legacy1") == []
