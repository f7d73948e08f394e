"""The monitor's handler on real wire traffic (no zenoh): what it audits, checks and records."""

import numpy as np
import pytest
from traffic import info_of, traffic

from tether.connectivity import lambda2_every
from tether.monitor.live.handler import Monitor, Recording
from tether.monitor.log import records as r
from tether.scenario import resolve
from tether.wire import State, encode_batch, keys

TICKS = 30


@pytest.fixture(scope="module")
def strict():
    return resolve("paper", bound="strict")


def feed(monitor: Monitor, messages, burst: int = 1) -> list[r.Entry]:
    messages, out = list(messages), []
    for k in range(0, len(messages), burst):
        out += monitor.on_samples(messages[k : k + burst])
    return out + monitor.close()


def of(entries, kind):
    return [e.message for e in entries if isinstance(e.message, kind)]


def test_a_well_behaved_run_has_every_step_audited_and_no_violation(strict):
    monitor = Monitor(info_of(strict, TICKS))
    entries = feed(monitor, traffic(strict, TICKS))
    summary = monitor.summary("x.mcap")
    assert summary["audited"] == strict.robots * TICKS
    assert summary["violations"] == 0 and summary["unaudited"] == 0 and summary["rejected_messages"] == 0
    assert summary["phase"] == "done" and summary["first_tick"] == 0 and summary["states_recorded"] == TICKS + 1
    assert [t.tick for t in of(entries, r.TickReadings)] == list(range(TICKS))
    assert [t.tick for t in of(entries, r.TickCommands)] == list(range(TICKS))
    assert all(t.answered.all() for t in of(entries, r.TickCommands))


def test_a_misbehaving_robot_is_caught_and_named(strict):
    monitor = Monitor(info_of(strict, TICKS))
    entries = feed(monitor, traffic(strict, TICKS, scale={5: 4.0, 9: 4.0}))
    summary = monitor.summary("x.mcap")
    offences = of(entries, r.Offence)
    assert summary["violations"] == len(offences) > 0 and set(summary["violators"]) <= {"r005", "r009"}
    assert {o.rid for o in offences} <= {"r005", "r009"} and all(o.position is not None for o in offences)
    assert any("r005" in e.message and "over the bound" in e.message for e in of(entries, r.Event))


def test_held_robots_are_unaudited_not_violations(strict):
    monitor = Monitor(info_of(strict, TICKS))
    entries = feed(monitor, traffic(strict, TICKS, silent=frozenset({3})))
    summary = monitor.summary("x.mcap")
    assert summary["violations"] == 0
    assert summary["unaudited"] == TICKS and summary["audited"] == (strict.robots - 1) * TICKS
    assert not any(t.answered[3] for t in of(entries, r.TickCommands))


def test_record_options_thin_the_robots_records_and_the_scene(strict):
    assert not of(feed(Monitor(info_of(strict, 10), Recording(mirror=False)), traffic(strict, 10)), r.TickReadings)
    entries = feed(Monitor(info_of(strict, 10), Recording(every=5)), traffic(strict, 10))
    assert [s.tick for s in of(entries, State)] == list(range(11))
    assert [t.tick for t in of(entries, r.TickReadings)] == [0, 5]
    assert [f.tick for f in of(entries, r.Frame)] == [0, 5, 10]
    assert not of(entries, r.Broken)  # strict keeps every link


def test_a_link_break_gets_its_highlight_between_full_frames():
    corner = resolve("paper")  # the paper's mode, which breaks links
    entries = feed(Monitor(info_of(corner, 10), Recording(every=5)), traffic(corner, 10))
    broke = {link.connectivity.tick for link in of(entries, r.Link) if len(link.connectivity.broken)}
    assert broke - {0, 5, 10}, "the check needs a break between full frames"
    assert {b.tick for b in of(entries, r.Broken)} == broke
    assert len(of(entries, r.Frame)) == 3


def test_lambda2_on_a_cadence_says_when_it_was_computed(strict):
    rows = of(feed(Monitor(info_of(strict, 10), Recording(lambda2_every=4)), traffic(strict, 10)), r.Link)
    assert [link.lambda2_tick for link in rows] == [0, 0, 0, 0, 4, 4, 4, 4, 8, 8, 8]
    every = {
        link.connectivity.tick: link.lambda2
        for link in of(feed(Monitor(info_of(strict, 10)), traffic(strict, 10)), r.Link)
    }
    assert all(link.lambda2 == every[link.lambda2_tick] > 0 for link in rows)
    assert lambda2_every(32) == lambda2_every(128) == 1 and lambda2_every(256) == 10


def test_travel_figures_follow_the_leader(strict):
    monitor = Monitor(info_of(strict, TICKS))
    rows = of(feed(monitor, traffic(strict, TICKS)), r.Link)
    paths = [link.travel["leader_path"] for link in rows]
    assert paths[0] == 0.0 and all(b >= a for a, b in zip(paths, paths[1:]))
    assert monitor.summary("x")["max_leader_lag"] >= rows[-1].travel["leader_lag"] > 0


def test_bursts_and_message_order_change_nothing(strict):
    """The loop hands the handler whatever burst arrived; commands may come before or after all
    readings of their tick: the same records, rejections and counts."""
    messages = list(traffic(strict, TICKS, scale={5: 4.0}))
    messages[70:70] = [(keys.reading("unit", "r003"), b"\x00junk"), ("tether/another/robot/g0/r001/reading", b"")]
    apart = list(traffic(strict, TICKS, scale={5: 4.0}, interleave=False))
    apart[70:70] = messages[70:72]

    def view(entries):
        return [
            (type(e.message).__name__, getattr(e.message, "tick", None))
            for e in entries
            if not isinstance(e.message, r.Event)
        ]

    results = []
    for stream, burst in ((messages, 1), (messages, 50), (apart, 7), (apart, 1000)):
        monitor = Monitor(info_of(strict, TICKS), clock=lambda: 7)
        entries = feed(monitor, stream, burst)
        summary = monitor.summary("x")
        results.append(
            (sorted(view(entries)), summary["violations"], summary["audited"], summary["rejected_by_reason"])
        )
    assert all(result == results[0] for result in results[1:])
    assert results[0][1] > 0 and results[0][3] == {"undecodable": 1, "unknown-key": 1}


def test_an_agents_commands_of_a_tick_are_audited_as_each_robots_own(strict):
    """One `commands` message a tick from the agent: the same records and audit as one command
    per robot; a bad row is rejected alone, a message on another agent's key whole."""
    results = []
    for batched in (False, True):
        monitor = Monitor(info_of(strict, TICKS), clock=lambda: 7)
        entries = feed(monitor, traffic(strict, TICKS, scale={5: 4.0}, silent=frozenset({3}), batched=batched))
        summary = monitor.summary("x")
        commands = [(t.tick, t.answered.tolist(), t.steps.tolist()) for t in of(entries, r.TickCommands)]
        results.append((commands, summary["violations"], summary["audited"], summary["unaudited"]))
    assert results[0] == results[1] and results[1][1] > 0 and results[1][3] == TICKS
    messages = list(traffic(strict, TICKS, batched=True))
    at = next(k for k, (key, _) in enumerate(messages) if key.endswith("/commands"))
    key, payload = messages[at]
    bad = encode_batch(0, np.array([0, 999]), np.array([[np.nan, 0.0], [0.0, 0.0]]), "a1")
    messages[at:at] = [(key, bad), (keys.agent_commands("unit", "a2"), payload), (key, b"\x00")]
    monitor = Monitor(info_of(strict, TICKS))
    feed(monitor, messages)
    summary = monitor.summary("x")
    assert summary["rejected_by_reason"] == {"non-finite": 1, "unknown-robot": 1, "schema": 1, "undecodable": 1}
    assert summary["audited"] == strict.robots * TICKS and summary["violations"] == 0


def test_a_late_monitor_says_from_which_tick_it_recorded(strict):
    messages = list(traffic(strict, TICKS))
    start = next(
        k for k, (key, p) in enumerate(messages) if key.endswith("/world/state") and State.decode(p).tick == 12
    )
    monitor = Monitor(info_of(strict, TICKS))
    feed(monitor, messages[start:])
    summary = monitor.summary("x")
    assert summary["first_tick"] == 12 and summary["states_recorded"] == TICKS - 12 + 1
    links = {
        link.connectivity.tick: link.connectivity.links
        for link in of(feed(Monitor(info_of(strict, TICKS)), messages), r.Link)
    }
    assert summary["links_initial"] == links[12] != links[0]
    assert summary["audited"] == strict.robots * (TICKS - 12)


def test_the_monitor_follows_robots_that_join_and_leave():
    """examples/scenarios/open-group.toml's traffic (§VII): the monitor grows its routes for the
    newcomers, audits every step (each tick settles without waiting for robots that left or were
    not there yet), checks connectivity over present robots, draws only them with the leader's own
    id, and counts joins, leaves and refusals by reason."""
    from pathlib import Path

    import runlog

    scenario = resolve(str(Path(__file__).resolve().parents[2] / "examples" / "scenarios" / "open-group.toml"))
    messages, states = runlog.run(scenario, scenario.ticks)
    monitor = Monitor(runlog.info_of(scenario, scenario.ticks))
    entries = feed(monitor, [(key, payload) for _, key, payload in messages])
    summary = monitor.summary("x.mcap")
    assert (summary["robots_start"], summary["robots_end"], summary["joins"], summary["leaves"]) == (8, 10, 3, 1)
    assert summary["refusals"] == {"departed": 1, "leader": 1, "out_of_range": 1, "unknown_robot": 1}
    assert summary["rejected_messages"] == 0 and summary["violations"] == 0 and summary["unaudited"] == 0
    assert summary["audited"] == sum(
        int(s.present.sum()) if s.present is not None else len(s.positions) for t, s in states.items() if t < 120
    )
    assert summary["disconnected_ticks"] == 0 and summary["link_breaks"] == 0
    frames = {f.tick: f for f in of(entries, r.Frame)}
    assert len(frames[0].positions) == 8 and len(frames[40].positions) == 9 and len(frames[120].positions) == 10
    assert frames[120].rid == "r000" and frames[120].leader == 0
    events = [e.message for e in of(entries, r.Event)]
    assert any("tick 40: robot r007 left the group (9 robots; asked by scenario)" in e for e in events), events
