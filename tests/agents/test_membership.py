"""Who steers which robot (agents.membership.Roster): from the same tokens every agent decides the
same, races end with the smallest id, adopters share the robots no one steers."""

from tether.agents.membership import Roster
from tether.wire import keys

RUN, N = "m", 10


def token(agent: str, robot: int) -> str:
    return keys.claim(RUN, keys.rid(robot, N), agent)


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
    assert shares == [[1, 4, 7], [2, 5, 8], [3, 6, 9]]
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
