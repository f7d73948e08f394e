"""The open group's judging rules (tether.model.group, paper §VII): cut vertices found exactly,
joins out of range refused, every malformed or impossible request refused with its reason."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tether import geometry
from tether.model import group as g
from tether.scenario.parse import from_dict
from tether.sim import simulate

D_MAX, D_M = 1.0, 0.9


@st.composite
def groups(draw, dim=2):
    robots = draw(st.integers(1, 14))
    flat = draw(st.lists(st.floats(-2.0, 2.0), min_size=robots * dim, max_size=robots * dim))
    positions = np.array(flat).reshape(robots, dim)
    present = np.array(draw(st.lists(st.booleans(), min_size=robots, max_size=robots)))
    return positions, present


def brute_cuts(positions, present):
    """Vertices whose removal adds a component, by removing each and counting."""
    members = np.flatnonzero(present)
    pairs = g.present_links(positions, present, D_MAX)
    before = geometry.component_count(len(members), g._compact(pairs, members, len(positions)))
    out = []
    for v in members:
        rest = present.copy()
        rest[v] = False
        kept = np.flatnonzero(rest)
        after = geometry.component_count(len(kept), geometry.links(positions[kept], D_MAX))
        if after > before:
            out.append(int(v))
    return out


@settings(max_examples=300, deadline=None)
@given(groups())
def test_cut_vertices_exact(data):
    positions, present = data
    pairs = g.present_links(positions, present, D_MAX)
    found = g.cut_vertices(len(positions), pairs, np.flatnonzero(present)).tolist()
    assert found == brute_cuts(positions, present)


@settings(max_examples=200, deadline=None)
@given(groups(), st.integers(0, 13))
def test_leave_refused_exactly_for_cut_vertices(data, robot):
    positions, present = data
    group = g.Group(positions, present)
    if robot >= len(positions) or not present[robot] or present.sum() == 1:
        with pytest.raises(g.Refused):
            g.judge_leave(group, robot, D_MAX)
        return
    cut = robot in brute_cuts(positions, present)
    try:
        g.judge_leave(group, robot, D_MAX)
        refused = None
    except g.Refused as exc:
        refused = exc.reason
    assert refused == (g.Refusal.CUT_VERTEX if cut else None)
    assert g.judge_leave(group, robot, D_MAX, split=True) == robot  # the flag applies it anyway


@settings(max_examples=200, deadline=None)
@given(groups(), st.lists(st.integers(0, 13), max_size=6))
def test_the_leaves_of_one_tick_are_judged_in_order_as_one_at_a_time(data, leaving):
    """regroup computes the present links once a tick and drops each leaver's: the same decisions
    as judging each leave against a group whose links are computed afresh."""
    positions, present = data
    _, decided = g.regroup(g.Group(positions, present), 5, (), leaving, D_MAX, D_M)
    here = present.copy()
    for robot, d in zip(leaving, decided):
        try:
            assert g.judge_leave(g.Group(positions, here), robot, D_MAX) == robot == d.robot and d.applied
            here[robot] = False
        except g.Refused as exc:
            assert not d.applied and (d.reason, d.detail) == (exc.reason, exc.detail)


@settings(max_examples=300, deadline=None)
@given(groups(dim=3), st.lists(st.floats(-4.0, 4.0), min_size=3, max_size=3))
def test_join_refused_out_of_range(data, point):
    positions, present = data
    group = g.Group(positions, present)
    members = np.flatnonzero(present)
    gaps = np.linalg.norm(positions[members] - np.array(point), axis=1) if len(members) else np.array([np.inf])
    try:
        g.judge_join(group, point, D_M)
        refused = None
    except g.Refused as exc:
        refused = exc.reason
    if gaps.min() > D_M or not len(members):
        assert refused == g.Refusal.OUT_OF_RANGE
    elif gaps.min() == 0:
        assert refused == g.Refusal.COINCIDES
    else:
        assert refused is None


def test_join_refusals_name_their_reason():
    group = g.Group(np.zeros((1, 2)), np.array([True]))
    arena = np.array([[-1.0, 1.0], [-1.0, 1.0]])
    cases = {
        g.Refusal.MALFORMED: "nope",
        g.Refusal.DIMENSION: [0.1, 0.1, 0.1],
        g.Refusal.NOT_FINITE: [np.nan, 0.0],
        g.Refusal.OUTSIDE: [1.5, 0.0],
        g.Refusal.COINCIDES: [0.0, 0.0],
        g.Refusal.OUT_OF_RANGE: [0.95, 0.0],
    }
    for reason, position in cases.items():
        with pytest.raises(g.Refused) as exc:
            g.judge_join(group, position, D_M, arena)
        assert exc.value.reason == reason
        assert "\n" not in str(exc.value)


def test_leave_refusals_name_their_reason():
    positions = np.array([[0.0, 0.0], [0.8, 0.0], [1.6, 0.0]])  # a path 0 - 1 - 2
    group = g.Group(positions, np.array([True, True, False]), leader=0)
    for robot, reason in [
        (5, g.Refusal.UNKNOWN),
        (2, g.Refusal.DEPARTED),
        (0, g.Refusal.LEADER),
        ("1", g.Refusal.MALFORMED),
        (True, g.Refusal.MALFORMED),
    ]:
        with pytest.raises(g.Refused) as exc:
            g.judge_leave(group, robot, D_MAX)
        assert exc.value.reason == reason
    with pytest.raises(g.Refused) as exc:
        g.judge_leave(g.Group(positions, np.array([True, True, True])), 1, D_MAX)
    assert exc.value.reason == g.Refusal.CUT_VERTEX and "1, 1" in exc.value.detail
    with pytest.raises(g.Refused) as exc:
        g.judge_leave(g.Group(positions, np.array([False, True, False])), 1, D_MAX)
    assert exc.value.reason == g.Refusal.LAST


def test_regroup_in_order_next_index_never_reused():
    positions = np.array([[0.0, 0.0], [0.8, 0.0]])
    group = g.Group(positions, np.array([True, True]), leader=0)
    # a chain: the second newcomer is in range only of the first; a repeated leave is refused
    after, decided = g.regroup(
        group, 5, joins=[[1.6, 0.0], [2.4, 0.0]], leaves=[1, 1], d_max=D_MAX, d_m=D_M, split=True
    )
    assert [(d.kind, d.applied, d.robot) for d in decided] == [
        ("leave", True, 1),
        ("leave", False, 1),
        ("join", False, -1),  # robot 1 left: [1.6, 0] is 1.6 from robot 0
        ("join", False, -1),
    ]
    assert decided[1].reason == g.Refusal.DEPARTED
    after, decided = g.regroup(after, 6, joins=[[0.5, 0.5], [1.0, 0.8]], d_max=D_MAX, d_m=D_M)
    assert [d.robot for d in decided] == [2, 3] and after.present.tolist() == [True, False, True, True]
    assert g.tally(2, 3, decided) == {"robots_start": 2, "robots_end": 3, "joins": 2, "leaves": 0, "refusals": {}}


SCENARIO = {
    "name": "open",
    "ticks": 60,
    "params": {"bound": "rng"},
    "positions": [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0], [10.0, 8.0]],
    "leader": {"index": 0, "heading": 180},
    "join": [{"tick": 10, "positions": [[20.0, 9.0], [40.0, 0.0]]}],
    "leave": [{"tick": 20, "robots": [3, 1]}, {"tick": 30, "robots": [2], "split": True}],
}


def test_simulate_joins_and_leaves_deterministic():
    scenario = from_dict(SCENARIO)
    a, b = simulate(scenario, keep_positions=True), simulate(scenario, keep_positions=True)
    assert np.array_equal(a.positions, b.positions, equal_nan=True)
    summary = a.summary()
    assert (summary["robots_start"], summary["robots_end"], summary["joins"], summary["leaves"]) == (4, 3, 1, 2)
    assert summary["refusals"] == {"cut_vertex": 1, "out_of_range": 1}
    assert a.members[9:11] == [4, 5] and a.members[-1] == 3
    assert a.positions.shape == (61, 5, 2) and np.isnan(a.positions[0, 4]).all()


def test_scenario_join_leave_fields_checked():
    from tether.errors import ScenarioError

    for bad, field in [
        ({"join": [{"tick": -1, "positions": [[0, 0]]}]}, "join[0].tick"),
        ({"join": [{"tick": 1, "positions": [[0, 0, 0]]}]}, "join[0].positions[0]"),
        ({"join": [{"tick": 1}]}, "join[0].positions"),
        ({"leave": [{"tick": 1, "robots": []}]}, "leave[0].robots"),
        ({"leave": [{"tick": 1, "robots": [1], "split": 1}]}, "leave[0].split"),
        ({"leave": [{"tick": 1, "robots": [1], "when": 1}]}, "leave[0].when"),
    ]:
        with pytest.raises(ScenarioError) as exc:
            from_dict({**SCENARIO, "join": [], "leave": [], **bad})
        assert exc.value.field == field
    again = from_dict(from_dict(SCENARIO).to_dict())
    assert again.requests(20) == ([], [3, 1], (False, False)) and len(again.joins) == 1


def test_one_split_flag_per_leave():
    group = g.Group(np.array([[0.0, 0.0], [0.8, 0.0]]), np.array([True, True]))
    with pytest.raises(ValueError, match="split flags"):
        g.regroup(group, 0, leaves=[1], split=(), d_max=D_MAX, d_m=D_M)
