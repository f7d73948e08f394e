"""A restarted monitor's log (`tether monitor` again on the same --out while the run goes on):
which earlier log it continues, the gap it states, and `tether inspect` on either log and on the
chain, below the bus."""

import pytest
from runlog import Written, info_of, run, ticks, write

from tether.monitor.analysis import inspect, segments, whole
from tether.monitor.analysis.logfile import LogError
from tether.monitor.live.node import opening, segment_of
from tether.scenario import resolve

TICKS = 120


@pytest.fixture(scope="module")
def traffic():
    scenario = resolve("paper", ticks=TICKS, bound="strict")
    messages, _ = run(scenario, TICKS)
    return scenario, messages


@pytest.fixture(scope="module")
def logs(traffic, tmp_path_factory):
    """The logs several tests read: the whole run ("whole"), and a monitor killed after tick 40
    ("0..40 cut"); each test copies them to its own folder."""
    scenario, messages = traffic
    written, info = Written(tmp_path_factory.mktemp("logs")), info_of(scenario, TICKS, "w1")
    return {
        "whole": lambda path: written.copy(path, "whole", info, messages),
        "0..40 cut": lambda path: written.copy(path, "0..40 cut", info, ticks(messages, 0, 40), closed=False),
    }


def test_the_chain_is_x_then_x_1_then_x_2(tmp_path):
    out = tmp_path / "x.mcap"
    assert segments.path_of(out, 0) == out and segments.path_of(out, 2) == tmp_path / "x.2.mcap"
    assert segments.latest(out) is None
    out.write_bytes(b"")
    (tmp_path / "x.1.mcap").write_bytes(b"")
    (tmp_path / "x.10.mcap").write_bytes(b"")
    (tmp_path / "x.old.mcap").write_bytes(b"")
    assert segments.latest(out) == 10


def test_a_restarted_monitor_continues_only_an_unfinished_log_of_its_own_run(tmp_path, traffic, logs):
    scenario, messages = traffic
    out, info = tmp_path / "x.mcap", info_of(scenario, TICKS, "w1")
    assert segment_of(out, info) == (out, {})  # nothing there: the log itself
    out.write_bytes(b"")
    assert segment_of(out, info) == (out, {})  # a monitor killed before it wrote anything
    logs["0..40 cut"](out)
    path, segment = segment_of(out, info)
    assert path == tmp_path / "x.1.mcap"
    assert segment == {"index": 1, "previous": "x.mcap", "previous_last_tick": 40, "first": "x.mcap"}
    assert segments.previous(out, info_of(scenario, TICKS, "w2")) is None  # a new world: a new run, as before
    assert segments.previous(out, info_of(scenario, TICKS, "w2", {"tick": 30, "log": "x.mcap"})).last_tick == 40
    assert segments.previous(out, info_of(scenario, TICKS, "w1", seed=7)) is None  # another run of that name
    write(tmp_path / "x.1.mcap", info, ticks(messages, 55, 80), segment, closed=False)
    path, segment = segment_of(out, info)
    assert path == tmp_path / "x.2.mcap" and segment["previous"] == "x.1.mcap" and segment["previous_last_tick"] == 80
    finished = logs["whole"](tmp_path / "done.mcap")
    assert segment_of(finished, info) == (finished, {})  # the run ended in it: replaced, as before
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(b"this is no log, and it is not overwritten")
    with pytest.raises(LogError, match="not overwritten"):
        segment_of(broken, info)


def test_the_gap_is_stated_by_the_new_log_and_by_inspect_on_either_log_and_on_both(tmp_path, traffic, logs):
    scenario, messages = traffic
    out, info = logs["0..40 cut"](tmp_path / "x.mcap"), info_of(scenario, TICKS, "w1")
    path, segment = segment_of(out, info)
    monitor = write(path, info, ticks(messages, 61, TICKS + 1), segment)
    events = [e.message for e in opening(monitor, info, segment)]
    assert [e.message for e in events] == [
        "recording resumed at tick 61 after a gap since tick 40: ticks 41..60 were not recorded "
        "(the ticks before are in x.mcap)"
    ]
    assert (
        segments.unseen(61, {}, segment) == "it continues x.mcap, which ends at tick 40: ticks 41..60 were not recorded"
    )
    later, _ = inspect.read(path)
    assert later["first_tick"] == 61 and later["segment"]["gap"] == [41, 60] and later["phase"] == "done"
    assert "SEGMENT 1: continues x.mcap (which ends at tick 40) from tick 61: ticks 41..60" in inspect.text(later)
    earlier, _ = inspect.read(out)
    assert earlier["cut_short"] and earlier["continued_by"] == {"file": "x.1.mcap", "first_tick": 61, "gap": [41, 60]}
    assert "CONTINUED by x.1.mcap from tick 61: ticks 41..60 were not recorded" in inspect.text(earlier)
    both = whole.read([path, out])
    assert both["gaps"] == [[41, 60]] and both["missing_ticks"] == 20 and not both["whole"]
    assert [s["file"] for s in both["segments"]] == [str(out), str(path)] and both["last_tick"] == TICKS
    assert "gaps                 41..60 (20 ticks no log recorded)" in whole.text(both)


def test_logs_that_overlap_hold_the_run_whole_and_logs_of_two_runs_are_refused(tmp_path, traffic):
    scenario, messages = traffic
    first, second = tmp_path / "first.mcap", tmp_path / "second.mcap"
    write(first, info_of(scenario, TICKS, "w1"), ticks(messages, 0, 70))
    resumed = info_of(scenario, TICKS, "w2", {"tick": 64, "log": "first.mcap"})
    monitor = write(second, resumed, ticks(messages, 64, TICKS + 1))
    assert [e.message.message for e in opening(monitor, resumed, {})] == [
        "the world resumed the run at tick 64 from first.mcap"
    ]
    assert segments.unseen(64, resumed.resumed, {}) is None
    assert segments.unseen(65, {}, {}) == "the ticks before were not seen"
    summary, _ = inspect.read(second)
    assert summary["resumed"] == {"tick": 64, "log": "first.mcap"} and "RESUMED" in inspect.text(summary)
    both = whole.read([first, second])
    assert both["whole"] and both["gaps"] == [] and both["phase"] == "done"
    other = tmp_path / "other.mcap"
    write(other, info_of(scenario, TICKS, "w1", seed=3), ticks(messages, 0, 10))
    with pytest.raises(LogError, match="not one run"):
        whole.read([first, other])
    alone = whole.read([second])
    assert alone["gaps"] == [[0, 63]] and not alone["whole"]


def test_inspect_exits_3_in_words_for_a_log_that_does_not_hold_its_run_whole(tmp_path, traffic, logs):
    """A monitor that started late (no resume, no segment) and a restarted monitor's segment read
    alone, even with no tick missing, do not hold the run from its first tick: exit 3, said in
    words; a whole log and a resumed world's log from its resume tick on exit 0."""
    from typer.testing import CliRunner

    from tether.cli import app

    scenario, messages = traffic
    info = info_of(scenario, TICKS, "w1")

    def inspected(path):
        result = CliRunner().invoke(app, ["inspect", str(path)])
        return result.exit_code, result.output

    code, shown = inspected(logs["whole"](tmp_path / "full.mcap"))
    assert code == 0 and "NOT WHOLE" not in shown, shown
    late = tmp_path / "late.mcap"
    write(late, info, ticks(messages, 30, TICKS + 1))
    code, shown = inspected(late)
    assert code == 3, shown
    said = "its monitor started late: it holds the run from tick 30 on, ticks 0..29 are in no log"
    assert f"NOT WHOLE: {said}" in shown and f"does not hold its run whole: {said}" in shown
    out = logs["0..40 cut"](tmp_path / "x.mcap")
    path, segment = segment_of(out, info)
    write(path, info, ticks(messages, 41, TICKS + 1), segment)
    code, shown = inspected(path)
    assert code == 3 and "it is segment 1 of the run's log: it holds the run from tick 41 on" in shown, shown
    assert "tether inspect x.mcap ... x.1.mcap" in shown
    code, shown = inspected(out)
    assert code == 3 and "cut short" in shown
    resumed = info_of(scenario, TICKS, "w2", {"tick": 64, "log": "first.mcap"})
    second = tmp_path / "second.mcap"
    write(second, resumed, ticks(messages, 64, TICKS + 1))
    assert inspected(second)[0] == 0
    assert CliRunner().invoke(app, ["inspect", str(out), str(path)]).exit_code == 0


def test_held_steps_are_said_in_words_by_the_log_inspect_and_the_summary(tmp_path, traffic, logs):
    """A step held for lateness (or a robot with no controller) makes the trajectory another than
    the seed's: the done event, `tether inspect` and the run's summary say so; with none, nothing."""
    from dataclasses import replace

    from tether.cli.common import summary_text
    from tether.monitor.live.events import Events
    from tether.monitor.log.records import WARNING
    from tether.wire import State, Status, keys

    scenario, messages = traffic
    held = [
        (t, k, replace(State.decode(p), held_steps=3 if t >= 50 else 0).encode() if k == keys.state("unit") else p)
        for t, k, p in messages
    ]
    path = tmp_path / "held.mcap"
    write(path, info_of(scenario, TICKS, "w1"), held)
    summary, _ = inspect.read(path)
    said = "3 steps were held (a command later than the --deadline, or a robot with no controller)"
    assert summary["held_steps"] == 3 and summary["not_reproducible"].startswith(said)
    assert f"NOT REPRODUCIBLE: {said}" in inspect.text(summary)
    assert f"NOT REPRODUCIBLE: {said}" in summary_text(
        {"held_steps": 3, "not_reproducible": summary["not_reproducible"]}
    )
    (done,) = Events([]).status(Status("done", TICKS, TICKS, 32, 3, {}, "", 1.0))
    assert done.level == WARNING and "the trajectory is not the seed's" in done.message
    clean, _ = inspect.read(logs["whole"](tmp_path / "clean.mcap"))
    assert clean["not_reproducible"] is None and "NOT REPRODUCIBLE" not in inspect.text(clean)
    (done,) = Events([]).status(Status("done", TICKS, TICKS, 32, 0, {}, "", 1.0))
    assert done.level != WARNING and "no held step" in done.message
