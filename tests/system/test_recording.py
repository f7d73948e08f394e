"""The MCAP log with real processes: every channel decodable in Foxglove, the audit catching a
misbehaving agent, a log that survives its monitor's SIGKILL, and `tether inspect` on both."""

import json
import signal
import subprocess
import sys
import time

import jsonschema
import pytest
from conftest import ROOT, processes_of, tether
from mcap.reader import NonSeekingReader, make_reader

from tether.launch import free_port

sys.path.insert(0, str(ROOT / "tests" / "monitor"))
from foxglove_rules import problems
from protobuf_mirror import decode

pytestmark = pytest.mark.process
ENTITY = {
    "timestamp",
    "frame_id",
    "id",
    "lifetime",
    "frame_locked",
    "metadata",
    "arrows",
    "cubes",
    "spheres",
    "cylinders",
    "lines",
    "triangles",
    "texts",
    "models",
}


def start(*args, **kwargs):
    return subprocess.Popen(
        [sys.executable, "-m", "tether", *map(str, args)],
        cwd=ROOT,
        stdin=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        **kwargs,
    )


def reap(*procs):
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_a_recorded_run_opens_in_foxglove_and_validates(tmp_path):
    out, summary = tmp_path / "run.mcap", tmp_path / "run.json"
    proc = tether(
        "run", "paper", "--ticks", 40, "--run", "rec1", "--out", out, "--summary", summary, "--quiet", "--ranges"
    )
    result = json.loads(summary.read_text())
    assert "violations" in proc.stdout and "unaudited" in proc.stdout
    assert result["violations"] == 0 and result["unaudited"] == 0 and result["audited"] == 32 * 40
    with open(out, "rb") as f:
        reader = make_reader(f)
        stats = reader.get_summary()
        validators, scenes, mirrored = {}, 0, set()
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding == "protobuf":  # the per-robot mirror, decoded from its schema record
                assert schema.encoding == "protobuf" and schema.name in ("tether.Reading", "tether.Command")
                mirrored.add((channel.topic, int(decode(schema.name, schema.data, message.data)["tick"])))
                continue
            assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
            if schema.id not in validators:
                assert problems(json.loads(schema.data)) == [], channel.topic
                validators[schema.id] = jsonschema.Draft202012Validator(json.loads(schema.data))
            data = json.loads(message.data)
            validators[schema.id].validate(data)
            if channel.topic == "/scene":
                assert schema.name == "foxglove.SceneUpdate"
                assert all(set(e) >= ENTITY for e in data["entities"])
                scenes += 1
            if channel.topic == "/monitor/events":
                assert schema.name == "foxglove.Log"
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    topics = {c.topic for c in stats.channels.values()}
    assert {
        "/world/state",
        "/monitor/connectivity",
        "/scene",
        "/monitor/events",
        "/world/status",
        "/robot/r000/reading",
        "/robot/r031/command",
    } <= topics
    assert scenes >= 41
    assert mirrored == {
        (f"/robot/r{i:03d}/{kind}", t) for i in range(32) for kind in ("reading", "command") for t in range(40)
    }
    assert {"run", "scenario", "params", "versions", "recording", "summary"} <= set(metadata)
    assert json.loads(metadata["run"]["seed"]) == 0 and "eclipse-zenoh" in metadata["versions"]
    shown = tether("inspect", out, "--json")
    inspected = json.loads(shown.stdout)
    assert not inspected["cut_short"] and inspected["violations"] == 0 and inspected["ticks"] == 40
    assert inspected["links_first"] == result["links_initial"] and inspected["links_last"] == result["links_final"]


def test_the_audit_catches_a_misbehaving_agent_and_names_its_robots(tmp_path):
    run, world_at, monitor_at = "bad1", f"tcp/127.0.0.1:{free_port()}", f"tcp/127.0.0.1:{free_port()}"
    out, summary = tmp_path / "bad.mcap", tmp_path / "bad.json"
    world = start(
        "world",
        "paper",
        "--bound",
        "strict",
        "--ticks",
        50,
        "--run",
        run,
        "--listen",
        world_at,
        "--monitors",
        1,
        "--deadline",
        0.5,
        stdout=subprocess.DEVNULL,
    )
    monitor = start(
        "monitor",
        "--run",
        run,
        "--listen",
        monitor_at,
        "--connect",
        world_at,
        "--out",
        out,
        "--summary",
        summary,
        "--no-mirror",
        stdout=subprocess.DEVNULL,
    )
    good = start(
        "agent",
        "--run",
        run,
        "--robots",
        "0-23",
        "--listen",
        "tcp/127.0.0.1:0",
        "--connect",
        world_at,
        "--connect",
        monitor_at,
        stdout=subprocess.DEVNULL,
    )
    bad = subprocess.Popen(
        [
            sys.executable,
            ROOT / "tests" / "system" / "misbehaving_agent.py",
            run,
            "24-31",
            "3",
            "bad",
            world_at,
            monitor_at,
        ],
        cwd=ROOT,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        assert world.wait(120) == 0 and monitor.wait(60) == 0
        assert good.wait(30) == 0 and bad.wait(30) == 0
    finally:
        reap(world, monitor, good, bad)
    result = json.loads(summary.read_text())
    assert result["phase"] == "done" and result["violations"] > 0
    assert result["violators"] and set(result["violators"]) <= {f"r0{i}" for i in range(24, 32)}
    assert result["unaudited"] == 0
    shown = tether("inspect", out).stdout
    assert "violators" in shown and max(result["violators"], key=result["violators"].get) in shown
    assert processes_of(run) == []


@pytest.mark.parametrize("audit_processes", [0, 1])  # the loop writes the log itself, or a log writer does
def test_a_log_survives_its_monitor_being_killed(tmp_path, audit_processes):
    run, world_at, monitor_at = (
        f"kill9x{audit_processes}",
        f"tcp/127.0.0.1:{free_port()}",
        f"tcp/127.0.0.1:{free_port()}",
    )
    out = tmp_path / "killed.mcap"
    world = start(
        "world",
        "paper",
        "--ticks",
        700,
        "--run",
        run,
        "--listen",
        world_at,
        "--monitors",
        1,
        "--deadline",
        0.5,
        "--progress",
        stdout=subprocess.PIPE,
        text=True,
    )
    monitor = start(
        "monitor",
        "--run",
        run,
        "--listen",
        monitor_at,
        "--connect",
        world_at,
        "--out",
        out,
        "--audit-processes",
        audit_processes,
        stdout=subprocess.DEVNULL,
    )
    agents = [
        start(
            "agent",
            "--run",
            run,
            "--robots",
            spec,
            "--listen",
            "tcp/127.0.0.1:0",
            "--connect",
            world_at,
            "--connect",
            monitor_at,
            stdout=subprocess.DEVNULL,
        )
        for spec in ("0-15", "16-31")
    ]
    try:
        killed = None
        for line in world.stdout:
            _, tick, _, rate = line.split()
            if int(tick) >= 250 and killed is None:
                monitor.send_signal(signal.SIGKILL)
                killed = time.time_ns(), int(tick), float(rate)
        assert world.wait(120) == 0
        assert all(a.wait(30) == 0 for a in agents)
        assert monitor.wait(10) == -signal.SIGKILL
    finally:
        reap(world, monitor, *agents)
    kill_ns, world_tick, rate = killed
    assert world_tick < 650, "the run ended before the kill"
    states = []
    with open(out, "rb") as f:
        try:
            for _, _, message in NonSeekingReader(f).iter_messages(topics=["/world/state"], log_time_order=False):
                states.append((message.log_time, json.loads(message.data)["tick"]))
        except Exception:
            pass  # the last chunk was cut mid-write
    last_ns, last_tick = states[-1]
    print(
        f"killed at world tick {world_tick} ({rate} ticks/s); log up to tick {last_tick}, "
        f"{(kill_ns - last_ns) / 1e9:.2f} s before the kill"
    )
    assert [t for _, t in states] == list(range(last_tick + 1))
    # everything the monitor recorded up to about one second before the kill is there ...
    assert kill_ns - last_ns < 1.2e9, f"last recorded state {(kill_ns - last_ns) / 1e9:.2f} s before the kill"
    # ... and the world was not much further on (its progress line is at most 0.5 s old)
    assert world_tick - last_tick < rate * 1.5 + 5, (world_tick, last_tick, rate)
    assert "CUT SHORT" in tether("inspect", out).stdout
    inspected = json.loads(tether("inspect", out, "--json").stdout)
    assert inspected["cut_short"] and inspected["ticks"] == last_tick and inspected["phase"] == "incomplete"
    assert processes_of(run) == []
