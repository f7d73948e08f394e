"""The claims rules of the wire contract (tether.wire.claims), the one home the world, the agents
and the monitor import: parsing a claim, a robot's owner, the adopters' deal."""

import itertools

import numpy as np
import pytest

from tether.wire import claims, keys
from tether.wire.robots import too_many_rows

RUN, N = "c", 12


def test_a_claim_key_names_its_robot_agent_and_kind():
    rid = keys.rid(7, N)
    assert claims.parse(keys.claim(RUN, rid, "a1"), RUN, N) == claims.Claim(7, "a1", False)
    assert claims.parse(keys.claim(RUN, rid, "a1", adopted=True), RUN, N) == claims.Claim(7, "a1", True)
    for key in (
        keys.claim("other", rid, "a1"),
        keys.claim(RUN, "r7", "a1"),  # not robot 7's own id
        keys.claim(RUN, keys.rid(N, N + 1), "a1"),  # out of range
        keys.claim(RUN, rid, "a1") + "/more",
        keys.reading(RUN, rid),
    ):
        assert claims.parse(key, RUN, N) is None, key


def test_one_token_claims_a_run_of_robots_of_one_key_group():
    n = 600  # three key groups: g0 (0-255), g1 (256-511), g2
    key = keys.claim(RUN, keys.rid(3, n), "a1", last=keys.rid(200, n))
    assert key == "tether/c/robot/g0/r003-r200/claim/a1"
    claim = claims.parse(key, RUN, n)
    assert claim == claims.Claim(3, "a1", False, 200) and claim.robots == range(3, 201)
    assert keys.claim(RUN, "r003", "a1", last="r003") == keys.claim(RUN, "r003", "a1")  # a run of one
    for bad in (
        "tether/c/robot/g0/r200-r003/claim/a1",  # last before first
        "tether/c/robot/g0/r003-r003/claim/a1",
        "tether/c/robot/g0/r003-r300/claim/a1",  # across key groups
        "tether/c/robot/g1/r003-r200/claim/a1",  # not its group
        "tether/c/robot/g0/r003-r20/claim/a1",  # not the robots' own ids
        "tether/c/robot/g0/r03-r200/claim/a1",
        "tether/c/robot/g0/r003-/claim/a1",
        "tether/c/robot/g0/r003-r200-r201/claim/a1",
    ):
        assert claims.parse(bad, RUN, n) is None, bad
    assert claims.parse(key, RUN, 100) is None  # robot 200 is not of a run of 100


def test_claim_runs_split_at_gaps_and_key_groups():
    assert claims.runs([]) == []
    assert claims.runs([5, 1, 2, 3, 7]) == [(1, 3), (5, 5), (7, 7)]
    assert claims.runs(range(250, 600)) == [(250, 255), (256, 511), (512, 599)]


def test_a_robot_stays_held_while_any_token_of_its_agent_covers_it():
    """An agent that releases robot 5 of its run 0-9 declares 0-4 and 6-9 before it undeclares
    0-9: robots kept are never unheld, robot 5 is free once the old token has gone."""
    h = claims.Holders(RUN, N)
    whole = keys.claim(RUN, keys.rid(0, N), "a1", last=keys.rid(9, N))
    h.update(whole, True)
    assert sorted(h.owners) == list(range(10)) and h.owner(11) is None
    parts = [
        keys.claim(RUN, keys.rid(0, N), "a1", last=keys.rid(4, N)),
        keys.claim(RUN, keys.rid(6, N), "a1", last=keys.rid(9, N)),
    ]
    for key in parts:
        h.update(key, True)
        assert sorted(h.owners) == list(range(10))
    h.update(whole, True)  # (a token seen twice is still one token)
    h.update(whole, False)
    assert sorted(h.owners) == [0, 1, 2, 3, 4, 6, 7, 8, 9]
    h.update(keys.claim(RUN, keys.rid(5, N), "b2", adopted=True), True)
    h.update(keys.claim(RUN, keys.rid(4, N), "a0"), True)
    assert h.owner(5) == "b2" and h.owner(4) == "a0"  # the smallest given id
    h.update(parts[0], False)
    assert h.owner(4) == "a0" and h.owner(3) is None and h.given(4)


def test_the_robot_key_check():
    assert keys.robot_of(keys.parse(keys.command(RUN, "r011")), N) == 11
    assert keys.robot_of(keys.parse(keys.command(RUN, "r012")), N) is None
    assert keys.robot_of(keys.parse(keys.command(RUN, "r11")), N) is None


def test_a_given_claim_goes_before_an_adopted_one_then_the_smallest_id():
    assert claims.owner({"a": True, "z": False, "y": False}) == "y"
    assert claims.owner({"b": True, "a": True}) == "a"
    assert claims.owner({}) is None


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("pool", [0, 1, 7, 32, 33])
def test_the_deal_splits_within_one_whatever_the_ids(n, pool):
    names = [f"a{k}" for k in range(n)]
    robots = list(range(0, 2 * pool, 2))
    first = claims.deal(robots, names)
    for order in itertools.islice(itertools.permutations(names), 6):
        assert claims.deal(list(reversed(robots)), order) == first
    sizes = [len(share) for share in first.values()]
    assert max(sizes) - min(sizes) <= 1
    assert sorted(r for share in first.values() for r in share) == robots


def test_holders_keep_each_robots_owner():
    h = claims.Holders(RUN, N)
    rid = keys.rid(3, N)
    h.update(keys.claim(RUN, rid, "a0", adopted=True), True)
    assert h.owner(3) == "a0" and not h.given(3)
    h.update(keys.claim(RUN, rid, "b9"), True)
    assert h.owner(3) == "b9" and h.given(3)
    h.update(keys.claim(RUN, rid, "b9"), False)
    assert h.owner(3) == "a0"
    h.update(keys.claim(RUN, rid, "a0", adopted=True), False)
    assert h.owner(3) is None and h.owners == {}
    assert h.update(keys.claim(RUN, "r3", "a0"), True) is None


def test_a_reading_has_fewer_rows_than_there_are_robots():
    assert too_many_rows(np.array([0, 11, 12, 40]), N).tolist() == [False, False, True, True]


def test_the_three_processes_take_the_rules_from_here():
    """The world, the agents and the monitor import the rules and compute no owner of their own."""
    import inspect

    from tether.agents import membership
    from tether.monitor.live import handler
    from tether.world import referee

    for module in (referee, membership, handler):
        source = inspect.getsource(module)
        assert "claims.Holders" in source or "claims.owner" in source, module.__name__
        assert "min(holders" not in source and "keys.rid(robot, self.robots)" not in source, module.__name__
    assert "too_many_rows" in inspect.getsource(handler)
