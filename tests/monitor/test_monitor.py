"""The monitor's handler on real wire traffic (no zenoh): the audit, the record options, and a
log written by the recorder and read back, whole and cut short."""

import json
import shutil

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader
from monitor.audit import Audit
from monitor.auditor import Inline
from monitor.logfile import open_log
from monitor.node import Monitor, Recording
from monitor.recorder import Recorder
from monitor.runinfo import metadata
from protobuf_mirror import decode
from traffic import info_of, traffic

from monitor import inspect, mirror, schemas
from tether.params import Params
from tether.scenario import resolve
from tether.wire import Command, Reading, keys

TICKS = 30


@pytest.fixture(scope="module")
def strict():
    return resolve("paper", bound="strict")


def feed(monitor: Monitor, messages) -> list:
    records = []
    for key, payload in messages:
        records += monitor.on_sample(key, payload)
    return records


def test_a_well_behaved_run_has_every_step_audited_and_no_violation(strict):
    monitor = Monitor(info_of(strict, TICKS))
    feed(monitor, traffic(strict, TICKS))
    monitor.close_audit()
    counts = monitor.robots.counts
    assert counts["audited"] == strict.robots * TICKS
    assert counts["violations"] == 0 and counts["unaudited"] == 0


def test_a_misbehaving_robot_is_caught_and_named(strict):
    monitor = Monitor(info_of(strict, TICKS))
    records = feed(monitor, traffic(strict, TICKS, scale={5: 4.0, 9: 4.0}))
    summary = monitor.summary("x.mcap")
    assert summary["violations"] > 0
    assert set(summary["violators"]) <= {"r005", "r009"}
    violations = [json.loads(d) for t, _, d, _ in records if t == schemas.VIOLATIONS_TOPIC]
    assert len(violations) == summary["violations"] and {v["rid"] for v in violations} <= {"r005", "r009"}
    events = [json.loads(d)["message"] for t, _, d, _ in records if t == schemas.EVENTS_TOPIC]
    assert any("r005" in e and "over the bound" in e for e in events)
    scenes = [json.loads(d) for t, _, d, _ in records if t == schemas.SCENE_TOPIC]
    assert any(e["id"].startswith("violation/r00") for s in scenes for e in s["entities"])


def test_held_robots_are_unaudited_not_violations(strict):
    monitor = Monitor(info_of(strict, TICKS))
    feed(monitor, traffic(strict, TICKS, silent=frozenset({3})))
    monitor.close_audit()
    counts = monitor.robots.counts
    assert counts["violations"] == 0
    assert counts["unaudited"] == TICKS and counts["audited"] == (strict.robots - 1) * TICKS


def test_the_audit_pairs_a_command_that_arrives_before_its_reading(strict):
    params = Params.from_dict(strict.params.to_dict())
    audit = Audit(params, ["r000", "r001"])
    reading = Reading(4, 2, np.array([12.0]), np.array([[0.0]]))  # bound (12.87 - 12) / 2 = 0.435
    audit.command(0, Command(4, np.array([0.5, 0.0]), "a"))
    audit.reading(0, reading)
    [violation] = audit.settle()
    assert violation.rid == "r000" and violation.tick == 4 and violation.length == 0.5
    audit.command(0, Command(4, np.array([9.0, 0.0]), "a"))  # a second command: ignored
    audit.reading(1, reading)
    audit.command(1, Command(4, np.array([0.4, 0.0]), "a"))
    audit.reading(1, Reading(5, 2, np.array([12.0]), np.array([[0.0]])))
    audit.command(1, Command(6, np.array([0.0, 0.0]), "a"))  # tick 5's command will never come
    audit.reading(1, Reading(6, 2, np.array([12.0]), np.array([[0.0]])))  # paired, admissible
    audit.reading(0, Reading(7, 2, np.array([12.0]), np.array([[0.0]])))
    audit.advance(7 + 2 * Audit.LAG)  # robot 0 was held: its reading is retired ...
    audit.command(0, Command(7, np.array([0.0, 0.0]), "a"))  # ... and a late command too
    assert audit.settle() == []
    assert (audit.audited, audit.violations, audit.unaudited) == (3, 1, 3)


@pytest.mark.parametrize("mode", ["strict", "corner", "corner-all", "safe"])
def test_the_batched_screen_never_overrules_admissible(mode):
    from agents.steering import admissible

    scenario = resolve("paper", bound=mode)
    params = Params.from_dict(scenario.params.to_dict())
    rng = np.random.default_rng(7)
    messages = list(traffic(scenario, 6))
    readings = [Reading.decode(p) for k, p in messages if k.endswith("/reading")]
    audit = Audit(params, [keys.rid(i, scenario.robots) for i in range(scenario.robots)])
    expected = 0
    for n, reading in enumerate(readings):
        robot = n % scenario.robots
        step = rng.normal(size=2) * rng.choice([0.01, 0.1, 0.5, 2.0])
        expected += not admissible(params, reading, step)
        audit.reading(robot, reading)
        audit.command(robot, Command(reading.tick, step, "a"))
    assert len(audit.settle()) == audit.violations == expected and audit.screen
    assert audit.audited == len(readings) and expected > 0


def test_record_options_thin_the_mirror_and_the_scene(strict):
    all_topics = {t for t, *_ in feed(Monitor(info_of(strict, 10)), traffic(strict, 10))}
    assert {"/robot/r000/reading", "/robot/r031/command", "/world/status", "/agent/a1/stats"} <= all_topics
    records = feed(Monitor(info_of(strict, 10), Recording(mirror=False)), traffic(strict, 10))
    assert not any(t.startswith("/robot/") for t, *_ in records)
    monitor = Monitor(info_of(strict, 10), Recording(every=5))
    records = feed(monitor, traffic(strict, 10))
    states = [json.loads(d)["tick"] for t, _, d, _ in records if t == schemas.STATE_TOPIC]
    readings = {
        int(decode("tether.Reading", mirror.READING_SCHEMA["data"], d)["tick"])
        for t, _, d, _ in records
        if t == "/robot/r000/reading"
    }
    frames = {
        int(m["value"])
        for t, _, d, _ in records
        if t == schemas.SCENE_TOPIC
        for e in json.loads(d)["entities"]
        if e["id"] == "robots"
        for m in e["metadata"]
        if m["key"] == "tick"
    }
    assert states == list(range(11)) and readings == {0, 5}
    broke = {
        json.loads(d)["tick"]
        for t, _, d, _ in records
        if t == schemas.CONNECTIVITY_TOPIC and json.loads(d)["broken_links"]
    }
    assert frames == {0, 5, 10} and not broke  # strict keeps every link


def test_a_link_break_gets_its_highlight_between_full_frames():
    corner = resolve("paper")  # the paper's mode, which breaks links
    records = feed(Monitor(info_of(corner, 10), Recording(every=5)), traffic(corner, 10))
    broke = {
        json.loads(d)["tick"]
        for t, _, d, _ in records
        if t == schemas.CONNECTIVITY_TOPIC and json.loads(d)["broken_links"]
    }
    ids = [e["id"] for t, _, d, _ in records if t == schemas.SCENE_TOPIC for e in json.loads(d)["entities"]]
    assert broke - {0, 5, 10}, "the check needs a break between full frames"
    assert {i for i in ids if i.startswith("broken/")} == {f"broken/{tick}" for tick in broke}
    assert ids.count("robots") == 3


def record(path, scenario, ticks, **options):
    monitor = Monitor(info_of(scenario, ticks), Recording(**options))
    recorder = Recorder(path)
    for name, data in metadata(monitor.info, {}).items():
        recorder.metadata(name, data)
    for key, payload in traffic(scenario, ticks, scale={7: 3.0}):
        for topic, schema, data, ns in monitor.on_sample(key, payload):
            recorder.write(topic, schema, data, ns)
    recorder.flush()
    return monitor, recorder


@pytest.fixture(scope="module")
def logged(tmp_path_factory, strict):
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    monitor, recorder = record(path, strict, TICKS)
    recorder.metadata("summary", monitor.summary(str(path)))
    recorder.close()
    return path, monitor.summary(str(path))


def test_every_channel_is_json_or_the_protobuf_mirror_and_every_message_decodes(logged):
    path, _ = logged
    with open(path, "rb") as f:
        reader = make_reader(f)
        validators, topics, mirrored = {}, set(), 0
        for schema, channel, message in reader.iter_messages():
            topics.add(channel.topic)
            if channel.message_encoding == "protobuf":
                assert schema.encoding == "protobuf" and channel.topic.startswith("/robot/")
                data = decode(schema.name, schema.data, message.data)
                assert 0 <= int(data["tick"]) < TICKS and data.get("agent", "a1") == "a1"
                mirrored += 1
                continue
            assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
            if schema.id not in validators:
                validators[schema.id] = jsonschema.Draft202012Validator(json.loads(schema.data))
            validators[schema.id].validate(json.loads(message.data))
        scene = [s for s in reader.get_summary().schemas.values() if s.name == "foxglove.SceneUpdate"]
        assert len(scene) == 1
    assert mirrored == 2 * 32 * TICKS
    assert {"/scene", "/monitor/events", "/monitor/connectivity", "/world/state", "/monitor/violations"} <= topics


def test_inspect_reads_back_what_the_monitor_counted(logged):
    path, expected = logged
    summary, series = inspect.read(path)
    assert not summary["cut_short"] and summary["indexed"]
    assert summary["ticks"] == TICKS and summary["states"] == TICKS + 1
    assert summary["links_first"] == expected["links_initial"] and summary["links_last"] == expected["links_final"]
    assert summary["link_breaks"] == expected["link_breaks"]
    assert summary["violations"] == expected["violations"] > 0 and set(summary["violators"]) == {"r007"}
    assert summary["channels"]["/robot/*/reading"]["messages"] == 32 * TICKS
    assert len(series.frames) == TICKS + 1 and len(series.leader_path) == TICKS + 1
    assert "violations" in inspect.text(summary)


def test_a_log_cut_short_reads_back_up_to_its_last_flushed_chunk(tmp_path, strict):
    path = tmp_path / "cut.mcap"
    record(path, strict, 12)  # flushed, never closed: no summary, no footer, as after a SIGKILL
    flushed = path.stat().st_size
    for size in (flushed, flushed - 7):
        cut = tmp_path / f"cut{size}.mcap"
        shutil.copyfile(path, cut)
        with open(cut, "r+b") as f:
            f.truncate(size)
        assert open_log(cut).cut_short
        summary, series = inspect.read(cut)
        assert summary["cut_short"] and not summary["indexed"]
        assert summary["robots"] == 32  # the metadata came first
        if size == flushed:
            assert summary["ticks"] == 12 and summary["states"] == 13
        assert "CUT SHORT" in inspect.text(summary)


def test_lambda2_on_a_cadence_says_when_it_was_computed(strict, tmp_path):
    from monitor import check

    records = feed(Monitor(info_of(strict, 10), Recording(lambda2_every=4)), traffic(strict, 10))
    rows = [json.loads(d) for t, _, d, _ in records if t == schemas.CONNECTIVITY_TOPIC]
    assert [r["lambda2_tick"] for r in rows] == [0, 0, 0, 0, 4, 4, 4, 4, 8, 8, 8]
    every = {
        json.loads(d)["tick"]: json.loads(d)["lambda2"]
        for t, _, d, _ in feed(Monitor(info_of(strict, 10)), traffic(strict, 10))
        if t == schemas.CONNECTIVITY_TOPIC
    }
    for r in rows:
        jsonschema.validate(r, schemas.CONNECTIVITY_SCHEMA)
        assert r["lambda2"] == every[r["lambda2_tick"]] > 0
    assert check.lambda2_every(32) == check.lambda2_every(128) == 1 and check.lambda2_every(256) == 10
    monitor, recorder = record(tmp_path / "cadence.mcap", strict, 10, lambda2_every=4)
    recorder.close()
    _, series = inspect.read(tmp_path / "cadence.mcap")
    assert series.lambda2_ticks == [0, 4, 8] and len(series.ticks) == 11


def test_a_batched_inline_audit_records_what_the_unbatched_one_does(strict):
    """The loop without helper processes (Inline(batch=True), flushed once a turn) logs the same
    records and counts as handling every message at once."""
    info = info_of(strict, TICKS)
    one = Monitor(info)
    messages = list(traffic(strict, TICKS, scale={5: 4.0}))
    expected = feed(one, messages) + one.take(one.robots.close())
    batched = Monitor(info, audit=Inline(info.params, one.rids, info.dim, 1, batch=True))
    got = []
    for k in range(0, len(messages), 50):  # a turn of the loop: some messages, then what the audit answers
        got += feed(batched, messages[k : k + 50]) + batched.audited()
    got += batched.take(batched.robots.close())

    def mirror(records):  # the per-robot mirror and the violations carry no log time in their data
        return sorted((t, d) for t, _, d, _ in records if t.startswith("/robot/") or t == schemas.VIOLATIONS_TOPIC)

    assert mirror(got) == mirror(expected) and len(mirror(got)) > 2 * strict.robots * TICKS
    assert sorted(t for t, *_ in got) == sorted(t for t, *_ in expected)
    assert batched.robots.counts == one.robots.counts and one.robots.counts["violations"] > 0


def test_a_burst_of_samples_records_what_they_record_one_by_one(strict):
    """`on_samples` (the loop's call for a burst) hands each run of robot messages to the audit
    at once, and keeps the order around the others: the same records, rejections and counts."""
    info = info_of(strict, TICKS)
    rids = [keys.rid(i, info.robots) for i in range(info.robots)]
    messages = list(traffic(strict, TICKS, scale={5: 4.0}))
    messages[70:70] = [(keys.reading(info.run, rids[3]), b"\x00junk"), ("tether/another/robot/r001/reading", b"")]
    for batch in (False, True):
        one, burst = (
            Monitor(info, clock=lambda: 7, audit=Inline(info.params, rids, info.dim, 1, batch=batch)) for _ in range(2)
        )
        expected, got = [], []
        for k in range(0, len(messages), 50):
            expected += feed(one, messages[k : k + 50]) + one.audited()
            got += burst.on_samples(messages[k : k + 50]) + burst.audited()
        expected += one.close_audit()
        got += burst.close_audit()
        if batch:  # running totals on /monitor/connectivity depend on when the batches were audited
            assert sorted(t for t, *_ in got) == sorted(t for t, *_ in expected)
            got, expected = (
                [r for r in records if r[0].startswith("/robot/") or r[0] == schemas.VIOLATIONS_TOPIC]
                for records in (got, expected)
            )
            got.sort(key=lambda r: (r[0], r[2]))
            expected.sort(key=lambda r: (r[0], r[2]))
        assert got == expected and len(got) > 2 * info.robots * TICKS
        assert burst.rejections.counts == one.rejections.counts == {"undecodable": 1, "unknown-key": 1}
        assert burst.robots.counts == one.robots.counts and one.robots.counts["violations"] > 0
