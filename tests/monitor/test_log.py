"""The log as Foxglove reads it: every channel's schema record is enough to decode its messages
(protobuf from the FileDescriptorSet the file carries; foxglove.* from the SDK's own schemas),
and what was recorded comes back exactly."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from traffic import info_of, traffic

from tether.monitor.live.handler import Monitor, Recording
from tether.monitor.log import channels, tether_pb2
from tether.monitor.log import records as r
from tether.monitor.log.recorder import Recorder
from tether.monitor.log.runinfo import metadata
from tether.monitor.log.scene import Scene
from tether.scenario import resolve

TICKS = 20
LOG = Path(__file__).resolve().parents[2] / "monitor" / "log"


def record(path, scenario, ticks, recording=Recording(), info=None, **traffic_options):
    monitor = Monitor(info or info_of(scenario, ticks), recording)
    recorder = Recorder(path, Scene(scenario.params.d_max, monitor.rids, recording.ranges))
    for name, data in metadata(monitor.info, {}).items():
        recorder.metadata(name, data)
    entries = []
    for message in traffic(scenario, ticks, **traffic_options):
        got = monitor.on_samples([message])
        entries += got
        recorder.write(got)
    last = monitor.close()
    recorder.write(last)
    return monitor, recorder, entries + last


def decoder(schema):
    """A message class built from the schema record alone, as Foxglove builds one."""
    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data).file
    pool = descriptor_pool.DescriptorPool()
    for file in files:
        pool.Add(file)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    scenario = resolve("paper", bound="strict")
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    monitor, recorder, entries = record(path, scenario, TICKS, Recording(ranges=True), scale={7: 3.0})
    recorder.metadata("summary", monitor.summary(str(path)))
    recorder.close()
    return path, scenario, entries


def test_every_channel_decodes_from_its_own_schema_record(logged):
    path, _, _ = logged
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        seen, classes = {}, {}
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == schema.encoding == "protobuf"
            cls = classes.setdefault(schema.id, decoder(schema))
            seen.setdefault(channel.topic, []).append(cls.FromString(message.data))
    names = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert names["/scene"] == "foxglove.SceneUpdate" and names["/monitor/events"] == "foxglove.Log"
    assert all(names[t] == n for t, n in channels.PROTO.items() if t in names)
    assert set(channels.PROTO) - set(names) == {"/world/target", "/world/group"}  # no target, no join or leave
    assert [m.tick for m in seen["/world/state"]] == list(range(TICKS + 1))
    assert [m.tick for m in seen["/robots/readings"]] == list(range(TICKS))
    assert {v.rid for v in seen["/monitor/violations"]} == {"r007"}
    frame = next(u for u in seen["/scene"] if any(e.id == "robots" for e in u.entities))
    robots = next(e for e in frame.entities if e.id == "robots")
    assert len(robots.spheres) == 31 and robots.lines[0].type == 2 and robots.frame_id == "world"
    assert {e.id for u in seen["/scene"] for e in u.entities} >= {"robots", "leader", "ranges"}
    assert any("over the bound" in e.message for e in seen["/monitor/events"])
    assert len(seen["/world/state"][0].positions) == 32 * 2


def test_the_robots_records_carry_the_wire_values_exactly(logged):
    path, _, entries = logged
    from tether.monitor.log import robots

    sent = {t.tick: t for t in (e.message for e in entries) if isinstance(t, r.TickReadings)}
    commands = {t.tick: t for t in (e.message for e in entries) if isinstance(t, r.TickCommands)}
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=["/robots/readings", "/robots/commands"]):
            if channel.topic == "/robots/readings":
                back = robots.decode_readings(tether_pb2.Readings.FromString(message.data))
                want = sent[back.tick]
                assert back.robots.tolist() == want.robots.tolist()
                for name in ("offsets", "ranges", "bearings", "goals", "leaders"):
                    np.testing.assert_array_equal(getattr(back.readings, name), getattr(want.readings, name))
            else:
                back = robots.decode_commands(tether_pb2.Commands.FromString(message.data))
                want = commands[back.tick]
                assert back.steps.tobytes() == want.steps.tobytes() and back.agents == want.agents


def test_the_proto_file_and_its_generated_module_agree(tmp_path):
    """tether_pb2.py is what `make proto` generates from tether.proto today."""
    pytest.importorskip("grpc_tools")
    subprocess.run(
        [sys.executable, "-m", "grpc_tools.protoc", f"-I{LOG}", f"--python_out={tmp_path}", str(LOG / "tether.proto")],
        check=True,
    )
    fresh, committed = descriptor_pb2.FileDescriptorProto(), descriptor_pb2.FileDescriptorProto()
    committed.MergeFromString(tether_pb2.DESCRIPTOR.serialized_pb)
    namespace: dict = {}
    exec(compile((tmp_path / "tether_pb2.py").read_text(), "fresh", "exec"), namespace)
    fresh.MergeFromString(namespace["DESCRIPTOR"].serialized_pb)
    assert fresh == committed


def _typed_readings(t: r.TickReadings) -> bytes:
    rows = t.readings
    leaders = np.flatnonzero(rows.leaders)
    return tether_pb2.Readings(
        tick=t.tick,
        dim=rows.dim,
        robots=t.robots.tolist(),
        offsets=rows.offsets.tolist(),
        ranges=rows.ranges.tolist(),
        bearings=rows.bearings.ravel().tolist(),
        leader=int(t.robots[leaders[0]]) if len(leaders) else -1,
        goal=rows.goals[leaders[0]].tolist() if len(leaders) else [],
    ).SerializeToString()


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("robots", [0, 1, 5, 300])
def test_the_readings_record_is_the_bytes_protobuf_writes(dim, robots):
    """/robots/readings is written from the arrays (tether.monitor.log.proto): byte for byte what
    the generated module writes for the same message."""
    from tether.monitor.log import robots as log
    from tether.readings import Readings

    rng = np.random.default_rng(dim * 1000 + robots)
    for tick, leader in ((0, None), (7, 0), (2**63 - 1, robots - 1)):
        counts = rng.integers(0, 9, size=robots)
        counts[: min(robots, 2)] = [0, 40][: min(robots, 2)]  # an empty reading; offsets past 127
        rows = int(counts.sum())
        goals, leaders = np.zeros((robots, dim)), np.zeros(robots, dtype=bool)
        if leader is not None and robots:
            leaders[leader], goals[leader] = True, rng.normal(size=dim)
        ranges = rng.uniform(0.0, 20.0, size=rows)
        ranges[:1] = 0.0
        bearings = rng.uniform(-3.0, 3.0, size=(rows, dim - 1))
        bearings[:1] = -0.0
        offsets = np.concatenate([[0], np.cumsum(counts)])
        readings = Readings(dim, offsets, ranges, bearings, goals, leaders)
        ids = np.sort(rng.choice(max(robots, 1) * 3, size=robots, replace=False)).astype(np.int64)
        t = r.TickReadings(tick, ids, readings)
        assert log.readings(t) == _typed_readings(t)


def _typed_commands(t: r.TickCommands) -> bytes:
    """/robots/commands as the generated module writes it (the log's writer before it was written from arrays)."""
    names = sorted({a for a in t.agents if a})
    index = {a: k for k, a in enumerate(names)}
    return tether_pb2.Commands(
        tick=t.tick,
        dim=t.steps.shape[1],
        steps=t.steps.ravel().tolist(),
        answered=t.answered.tolist(),
        lengths=np.linalg.norm(t.steps, axis=1).tolist(),
        agent=[index.get(a, 0) for a in t.agents],
        agents=names,
    ).SerializeToString()


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("robots", [0, 1, 5, 300])
@pytest.mark.parametrize("agents", [0, 1, 3, 200])
def test_the_commands_record_is_the_bytes_protobuf_writes(dim, robots, agents):
    """/robots/commands is written from the arrays: byte for byte what the generated module
    writes, with no agent, a few, and more than a one-byte varint's worth of them."""
    from tether.monitor.log import robots as log

    rng = np.random.default_rng(dim * 1000 + robots + agents)
    names = [f"a{k:03d}" for k in range(agents)]
    for tick in (0, 7, 2**63 - 1):
        answered = rng.random(robots) < 0.8 if agents else np.zeros(robots, dtype=bool)
        steps = np.where(answered[:, None], rng.normal(size=(robots, dim)), 0.0)
        steps[:1] = -0.0
        chosen = [names[k] for k in rng.integers(0, max(agents, 1), size=robots)] if agents else [""] * robots
        who = [a if ok else "" for a, ok in zip(chosen, answered.tolist())]
        t = r.TickCommands(tick, answered, steps, who)
        assert log.commands(t) == _typed_commands(t)
