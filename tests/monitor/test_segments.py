"""A restarted monitor's log (`tether monitor` again on the same --out while the run goes on):
which earlier log it continues, the gap it states, and `tether inspect` on either log and on the
chain, below the bus."""

import pytest
from runlog import info_of, run, ticks, write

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


def test_the_chain_is_x_then_x_1_then_x_2(tmp_path):
    out = tmp_path / "x.mcap"
    assert segments.path_of(out, 0) == out and segments.path_of(out, 2) == tmp_path / "x.2.mcap"
    assert segments.latest(out) is None
    out.write_bytes(b"")
    (tmp_path / "x.1.mcap").write_bytes(b"")
    (tmp_path / "x.10.mcap").write_bytes(b"")
    (tmp_path / "x.old.mcap").write_bytes(b"")
    assert segments.latest(out) == 10


def test_a_restarted_monitor_continues_only_an_unfinished_log_of_its_own_run(tmp_path, traffic):
    scenario, messages = traffic
    out, info = tmp_path / "x.mcap", info_of(scenario, TICKS, "w1")
    assert segment_of(out, info) == (out, {})  # nothing there: the log itself
    out.write_bytes(b"")
    assert segment_of(out, info) == (out, {})  # a monitor killed before it wrote anything
    write(out, info, ticks(messages, 0, 40), closed=False)
    path, segment = segment_of(out, info)
    assert path == tmp_path / "x.1.mcap"
    assert segment == {"index": 1, "previous": "x.mcap", "previous_last_tick": 40, "first": "x.mcap"}
    assert segments.previous(out, info_of(scenario, TICKS, "w2")) is None  # a new world: a new run, as before
    assert segments.previous(out, info_of(scenario, TICKS, "w2", {"tick": 30, "log": "x.mcap"})).last_tick == 40
    assert segments.previous(out, info_of(scenario, TICKS, "w1", seed=7)) is None  # another run of that name
    write(tmp_path / "x.1.mcap", info, ticks(messages, 55, 80), segment, closed=False)
    path, segment = segment_of(out, info)
    assert path == tmp_path / "x.2.mcap" and segment["previous"] == "x.1.mcap" and segment["previous_last_tick"] == 80
    finished = tmp_path / "done.mcap"
    write(finished, info, messages)
    assert segment_of(finished, info) == (finished, {})  # the run ended in it: replaced, as before
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(b"this is no log, and it is not overwritten")
    with pytest.raises(LogError, match="not overwritten"):
        segment_of(broken, info)


def test_the_gap_is_stated_by_the_new_log_and_by_inspect_on_either_log_and_on_both(tmp_path, traffic):
    scenario, messages = traffic
    out, info = tmp_path / "x.mcap", info_of(scenario, TICKS, "w1")
    write(out, info, ticks(messages, 0, 40), closed=False)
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
