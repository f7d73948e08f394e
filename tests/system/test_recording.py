"""The MCAP log with real processes: every channel decodable in Foxglove, the audit catching a
misbehaving agent, a log that survives its monitor's SIGKILL, and `tether inspect` on both."""

import json
import signal
import subprocess
import sys
import time

import pytest
from conftest import ROOT, Run, decoder, processes_of, tether
from mcap.reader import NonSeekingReader, make_reader

pytestmark = pytest.mark.process


def test_a_recorded_run_opens_in_foxglove_and_decodes(paper_run):
    out, proc = paper_run.out, paper_run.proc  # paper, --ticks 40, --ranges (conftest)
    result = json.loads(paper_run.summary.read_text())
    assert "violations" in proc.stdout and "unaudited" in proc.stdout
    assert result["violations"] == 0 and result["unaudited"] == 0 and result["audited"] == 32 * 40
    with open(out, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        stats = reader.get_summary()
        classes, by_topic = {}, {}
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == schema.encoding == "protobuf"  # every channel: Foxglove decodes it
            cls = classes.setdefault(schema.id, decoder(schema))
            by_topic.setdefault(channel.topic, []).append(cls.FromString(message.data))
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    names = {c.topic: stats.schemas[c.schema_id].name for c in stats.channels.values()}
    assert names["/scene"] == "foxglove.SceneUpdate" and names["/monitor/events"] == "foxglove.Log"
    assert {
        "/world/state",
        "/monitor/connectivity",
        "/world/status",
        "/robots/readings",
        "/robots/commands",
        "/agents/stats",
    } <= set(names)
    assert sum(any(e.id == "robots" for e in u.entities) for u in by_topic["/scene"]) == 41
    assert (
        [m.tick for m in by_topic["/robots/readings"]]
        == [m.tick for m in by_topic["/robots/commands"]]
        == list(range(40))
    )
    assert all(len(m.robots) == 32 for m in by_topic["/robots/readings"])
    assert all(len(m.answered) == 32 and all(m.answered) for m in by_topic["/robots/commands"])
    assert {"run", "scenario", "params", "versions", "recording", "summary"} <= set(metadata)
    assert json.loads(metadata["run"]["seed"]) == 0 and "eclipse-zenoh" in metadata["versions"]
    inspected = json.loads(tether("inspect", out, "--json").stdout)
    assert not inspected["cut_short"] and inspected["violations"] == 0 and inspected["ticks"] == 40
    assert inspected["links_first"] == result["links_initial"] and inspected["links_last"] == result["links_final"]


def test_the_audit_catches_a_misbehaving_agent_and_names_its_robots(tmp_path):
    run, out, summary = "bad1", tmp_path / "bad.mcap", tmp_path / "bad.json"
    with Run(tmp_path, run) as r:
        world = r.world("paper", "--bound", "strict", "--ticks", 50, "--monitors", 1, "--deadline", "none")
        monitor = r.monitor("--out", out, "--summary", summary, "--no-mirror")
        good = r.agent("0-23")
        with open(tmp_path / "bad.log", "w") as err:
            bad = subprocess.Popen(
                [sys.executable, ROOT / "tests" / "system" / "misbehaving_agent.py", run, "24-31", "3", "bad"]
                + [r.world_at, r.monitor_at],
                cwd=ROOT,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=err,
            )
        r.procs.append(bad)
        assert world.wait(120) == 0 and monitor.wait(60) == 0, r.log("world") + r.log("monitor")
        assert good.wait(30) == 0 and bad.wait(30) == 0, r.log("agent0") + r.log("bad")
    result = json.loads(summary.read_text())
    assert result["phase"] == "done" and result["violations"] > 0
    assert result["violators"] and set(result["violators"]) <= {f"r0{i}" for i in range(24, 32)}
    assert result["unaudited"] == 0
    shown = tether("inspect", out).stdout
    assert "violators" in shown and max(result["violators"], key=result["violators"].get) in shown
    assert processes_of(run) == []


def test_a_log_survives_its_monitor_being_killed(tmp_path):
    run, out = "kill9", tmp_path / "killed.mcap"
    with Run(tmp_path, run) as r:
        world = r.world("paper", "--ticks", 700, "--monitors", 1, "--deadline", 0.5, progress=True)
        monitor = r.monitor("--out", out)
        agents = r.agents("0-15", "16-31")
        killed = None
        for line in world.stdout:
            _, tick, _, rate = line.split()
            if int(tick) >= 250 and killed is None:
                monitor.send_signal(signal.SIGKILL)
                killed = time.time_ns(), int(tick), float(rate)
        assert world.wait(120) == 0, r.log("world")
        assert all(a.wait(30) == 0 for a in agents)
        assert monitor.wait(10) == -signal.SIGKILL
    kill_ns, world_tick, rate = killed
    assert world_tick < 650, "the run ended before the kill"
    states = []
    with open(out, "rb") as f:
        try:
            for schema, _, message in NonSeekingReader(f).iter_messages(topics=["/world/state"], log_time_order=False):
                states.append((message.log_time, decoder(schema).FromString(message.data).tick))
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
    shown = tether("inspect", out, check=False)
    assert shown.returncode == 3 and "CUT SHORT" in shown.stdout
    inspected = json.loads(tether("inspect", out, "--json", check=False).stdout)
    assert inspected["cut_short"] and inspected["ticks"] == last_tick and inspected["phase"] == "incomplete"
    assert processes_of(run) == []
