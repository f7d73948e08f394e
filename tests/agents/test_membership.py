"""Who steers which robot (agents.membership.Roster): from the same tokens every agent decides the
same, races end with the smallest id, a given claim goes before an adopter, adopters share the
robots no given claim holds within one robot, whatever the order their tokens come in."""

import random

import pytest

from tether.agents.membership import Roster
from tether.wire import claims, keys

RUN, N = "m", 10


def token(agent: str, robot: int, adopted: bool = False) -> str:
    return keys.claim(RUN, keys.rid(robot, N), agent, adopted)


def roster(agent: str, **kw) -> Roster:
    return Roster(RUN, N, agent, **kw)


def test_an_agent_claims_the_robots_it_wants_that_no_one_holds():
    r = roster("a2", wanted=frozenset(range(6)))
    for robot in (0, 1):
        r.seen(token("a1", robot), True, 0.0)
    assert r.to_claim(0.0, settled=True) == [2, 3, 4, 5]
    r.claimed([2, 3, 4, 5])
    assert r.to_claim(10.0) == [] and r.to_release() == []


def test_the_smallest_id_keeps_a_robot_both_claim():
    big, small = roster("b"), roster("a")
    for mine, other in ((big, "a"), (small, "b")):
        mine.claimed([3])
        mine.seen(token(other, 3), True, 0.0)
    assert big.to_release() == [3] and small.to_release() == []
    assert big.owner(3) == small.owner(3) == "a"


def test_a_robot_its_agent_left_is_claimed_after_patience():
    r = roster("b", wanted=frozenset({4}), patience=0.5)
    r.seen(token("a", 4), True, 0.0)
    assert r.to_claim(0.0, settled=True) == []
    r.seen(token("a", 4), False, 1.0)  # its agent's session ended
    assert r.to_claim(1.2) == [] and r.to_claim(1.6) == [4]
    r.seen(token("c", 4), True, 1.3)  # unless someone took it meanwhile
    assert r.to_claim(2.0) == []


def test_adopters_deal_out_the_robots_no_one_holds():
    agents = ["x1", "x2", "x3"]
    views = [roster(a, adopt=True) for a in agents]
    for view in views:
        for other in agents:
            view.seen(keys.adopter(RUN, other), True, 0.0)
        view.seen(token("fixed", 0), True, 0.0)
    shares = [view.to_claim(0.0, settled=True) for view in views]
    assert shares == [[1, 2, 3], [4, 5, 6], [7, 8, 9]]
    assert sorted(r for share in shares for r in share) == list(range(1, N))


def test_an_adopter_alone_takes_every_orphan_and_only_orphans():
    r = roster("z", adopt=True, wanted=frozenset(range(8)))
    r.seen(token("a", 2), True, 0.0)
    assert r.to_claim(0.0, settled=True) == [0, 1, 3, 4, 5, 6, 7]


def test_tokens_of_other_runs_or_no_robot_are_ignored():
    r = roster("a")
    assert r.seen(keys.claim("other", "r001", "b"), True, 0.0) is None
    assert r.seen(keys.claim(RUN, "r1", "b"), True, 0.0) is None  # not robot 1's own id (r001)
    assert r.seen(keys.claim(RUN, keys.rid(N, N + 1), "b"), True, 0.0) is None
    assert r.to_claim(0.0, settled=True) == list(range(N))


def test_a_given_claim_takes_a_robot_an_adopter_holds_and_the_adopter_lets_it_go():
    given, adopter = roster("z9", wanted=frozenset({2, 3})), roster("a0", adopt=True)
    adopter.claimed(list(range(N)))
    for robot in range(N):
        given.seen(token("a0", robot, adopted=True), True, 0.0)
    assert given.to_claim(0.0) == [2, 3]  # at once: the adopter's hold does not count against it
    given.claimed([2, 3])
    for robot in (2, 3):
        adopter.seen(token("z9", robot), True, 0.0)
    assert given.owner(2) == adopter.owner(2) == "z9"  # though "a0" < "z9"
    assert adopter.to_release() == [2, 3] and given.to_release() == []


def test_an_adopter_hands_a_robot_over_only_once_its_new_adopter_holds_it():
    old = roster("b", adopt=True)
    old.claimed(list(range(N)))
    old.seen(keys.adopter(RUN, "a"), True, 0.0)  # a newcomer: robots 0-4 are dealt to it
    assert old.to_release() == []
    old.seen(token("a", 0, adopted=True), True, 0.0)
    assert old.to_release() == [0]


def settle(views: list[Roster], order: random.Random, live: dict[str, bool], rounds: int = 12) -> None:
    """Membership rounds in which every view sees every token (`live`: key -> alive) in a
    shuffled order, as the agents' loops would (claims and releases reach all before the next)."""
    for step in range(rounds):
        now = 1.0 + step
        for view in views:
            lost = view.to_release()
            view.released(lost, now)
            gained = view.to_claim(now, settled=step == 0)
            view.claimed(gained)
            for robot in lost:
                live[token(view.agent, robot, view.adopt)] = False
            for robot in gained:
                live[token(view.agent, robot, view.adopt)] = True
        for view in views:
            samples = list(live.items())
            order.shuffle(samples)
            for key, alive in samples:
                view.seen(key, alive, now)


def owned(views: list[Roster]) -> dict[str, int]:
    """How many robots each agent owns, once every view agrees on every robot's owner."""
    owners = {robot: {view.owner(robot) for view in views} for robot in range(N)}
    assert all(len(o) == 1 for o in owners.values()), owners
    count = {view.agent: 0 for view in views}
    for o in owners.values():
        (agent,) = o
        assert agent is not None
        count[agent] += 1
    return count


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("n", [2, 3, 4])
def test_adopters_that_join_together_split_within_one_then_one_leaves(n, seed):
    order = random.Random(seed)
    names = order.sample([f"a{k:x}" for k in range(64)], n)
    views = [roster(a, adopt=True) for a in names]
    for view in views:  # each sees a random part of the others' adopter tokens at join
        for other in names:
            if other != view.agent and order.random() < 0.5:
                view.seen(keys.adopter(RUN, other), True, 0.0)
    live: dict[str, bool] = {}
    settle(views[:1], order, live, rounds=1)  # the first may even claim before the others look
    for view in views:
        for other in names:
            view.seen(keys.adopter(RUN, other), True, 0.5)
    settle(views, order, live)
    shares = owned(views)
    assert max(shares.values()) - min(shares.values()) <= 1 and sum(shares.values()) == N
    gone = views.pop(order.randrange(n))
    for view in views:
        view.seen(keys.adopter(RUN, gone.agent), False, 20.0)
    for robot in gone.mine:
        live[token(gone.agent, robot, True)] = False
    settle(views, order, live)
    if views:
        shares = owned(views)
        assert max(shares.values()) - min(shares.values()) <= 1 and sum(shares.values()) == N


def test_a_given_agent_keeps_its_robots_and_adopters_share_the_rest():
    order = random.Random(7)
    views = [roster("zz", wanted=frozenset(range(4))), roster("a1", adopt=True), roster("a2", adopt=True)]
    for view in views:
        for other in ("a1", "a2"):
            view.seen(keys.adopter(RUN, other), True, 0.0)
    live: dict[str, bool] = {}
    settle(views[1:], order, live, rounds=2)  # the adopters first: they take every robot
    settle(views, order, live)
    assert {r: views[0].owner(r) for r in range(4)} == dict.fromkeys(range(4), "zz")
    assert owned(views) == {"zz": 4, "a1": 3, "a2": 3}


def test_the_rule_is_the_one_of_the_wire_contract():
    assert claims.owner({"b": False, "a": True}) == "b"
    assert claims.owner({"b": True, "a": True}) == "a"
    assert claims.owner({}) is None
