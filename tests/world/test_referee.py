"""The world's referee: which commands count for a tick, and who owns each robot."""

import numpy as np
import pytest

from tether.wire import Rejection, encode_batch, encode_command, keys
from tether.world.referee import Claims, Collector

RUN = "t"


def claims(robots=3, owners=("a1", "a1", "a2")):
    c = Claims(RUN, robots)
    for i, agent in enumerate(owners):
        if agent:
            c.update(keys.claim(RUN, keys.rid(i, robots), agent), True)
    return c


def sample(robot, tick=0, agent="a1", step=(0.1, 0.2)):
    return keys.command(RUN, keys.rid(robot, 3)), encode_command(tick, np.array(step), agent)


def reasons(col, *samples):
    return [e.reason for e in col.offer(list(samples))]


def test_accepts_current_tick_from_the_claimant_and_holds_the_rest():
    col = Collector(RUN, 0, 2, claims())
    assert reasons(col, sample(0)) == []
    assert not col.complete
    assert reasons(col, sample(2, agent="a2")) == []
    assert col.held().tolist() == [1]
    np.testing.assert_array_equal(col.steps[1], [0, 0])
    np.testing.assert_array_equal(col.steps[0], [0.1, 0.2])


@pytest.mark.parametrize(
    "kwargs, reason",
    [
        ({"tick": 1}, Rejection.WRONG_TICK),
        ({"agent": "a2"}, Rejection.NOT_CLAIMANT),
        ({"step": (1.0, 2.0, 3.0)}, Rejection.SCHEMA),
    ],
)
def test_rejects_with_a_reason(kwargs, reason):
    col = Collector(RUN, 0, 2, claims())
    [error] = col.offer([sample(0, **kwargs)])
    assert error.reason == reason and error.key == keys.command(RUN, "r000")
    assert col.held().tolist() == [0, 1, 2]


def test_rejects_unknown_robots_keys_and_garbage():
    col = Collector(RUN, 0, 2, claims())
    payload = encode_command(0, np.zeros(2), "a1")
    assert reasons(
        col,
        (keys.command(RUN, "r099"), payload),
        (keys.command(RUN, "r000"), b"\x00\x01"),
        ("tether/other/robot/g0/r001/command", payload),
        (keys.state(RUN), payload),
    ) == [Rejection.UNKNOWN_ROBOT, Rejection.UNDECODABLE, Rejection.UNKNOWN_KEY, Rejection.UNKNOWN_KEY]
    assert col.held().tolist() == [0, 1, 2]


def test_second_command_for_a_tick_is_rejected_and_the_first_kept():
    col = Collector(RUN, 0, 2, claims())
    assert reasons(col, sample(0), sample(0, step=(5.0, 5.0))) == [Rejection.WRONG_TICK]
    assert reasons(col, sample(0, step=(6.0, 6.0))) == [Rejection.WRONG_TICK]
    np.testing.assert_array_equal(col.steps[0], [0.1, 0.2])


def test_robots_without_a_controller_are_not_waited_for():
    col = Collector(RUN, 0, 2, claims(owners=("a1", None, None)))
    col.offer([sample(0)])
    assert col.complete and col.held().tolist() == [1, 2]


def test_smaller_agent_id_owns_a_contested_robot_and_leaving_releases_it():
    c = claims()
    c.update(keys.claim(RUN, "r002", "a0"), True)
    assert c.owner(2) == "a0"
    col = Collector(RUN, 0, 2, c)
    c.update(keys.claim(RUN, "r002", "a0"), False)
    c.update(keys.claim(RUN, "r002", "a2"), False)
    col.claimed(2)
    assert c.owner(2) is None and c.live() == 2
    col.offer([sample(0), sample(1)])
    assert col.complete


def test_a_robot_that_changes_owner_mid_tick_is_not_waited_for_but_its_new_owner_is_heard():
    """With --deadline none a tick waits only for the owners it began with: a robot taken over
    mid-tick by a smaller id would otherwise keep it waiting for a command that comes next tick."""
    c = claims()
    col = Collector(RUN, 0, 2, c)
    c.update(keys.claim(RUN, "r002", "a0"), True)  # a0 < a2: it owns r002 from now on
    col.claimed(2)
    assert c.owner(2) == "a0" and 2 not in col.expected
    assert reasons(col, sample(2, agent="a2")) == [Rejection.NOT_CLAIMANT]
    col.offer([sample(0), sample(1)])
    assert col.complete and col.held().tolist() == [2]
    late = Collector(RUN, 1, 2, c)
    assert reasons(late, sample(2, tick=1, agent="a0")) == [] and 2 not in late.expected
    c.update(keys.claim(RUN, "r000", "a9"), True)  # a larger id: a1 keeps r000, and it is waited for
    late.claimed(0)
    assert 0 in late.expected


def test_claims_of_another_run_or_robot_change_nothing():
    c = claims()
    assert c.update(keys.claim("other", "r000", "a0"), True) is None
    assert c.update(keys.claim(RUN, "r007", "a0"), True) is None
    assert c.update(keys.state(RUN), True) is None
    assert c.owner(0) == "a1"


def test_a_batch_is_judged_as_each_command_alone():
    samples = [
        sample(0),
        (keys.command(RUN, "r099"), sample(0)[1]),
        sample(1, tick=3),
        (keys.command(RUN, "r001"), b"\x00"),
        sample(0, step=(5.0, 5.0)),
        sample(2, agent="a1"),
        sample(2, agent="a2", step=(1.0, 2.0, 3.0)),
        (keys.command(RUN, "r001"), encode_command(0, np.array([np.nan, 0.0]), "a1")),
        sample(2, agent="a2"),
    ]
    alone, batch = Collector(RUN, 0, 2, claims()), Collector(RUN, 0, 2, claims())
    expected = [(e.reason, e.detail, e.key) for s in samples for e in alone.offer([s])]
    assert [(e.reason, e.detail, e.key) for e in batch.offer(samples)] == expected
    np.testing.assert_array_equal(batch.steps, alone.steps)
    assert batch.held().tolist() == alone.held().tolist() == [1]


def batch(robots, tick=0, agent="a1", steps=None, key_agent=None):
    """An agent's `commands` message of `tick` steering `robots` (rows of 0.1, 0.2 unless `steps`)."""
    rows = np.tile([0.1, 0.2], (len(robots), 1)) if steps is None else np.asarray(steps, dtype=float)
    key = keys.agent_commands(RUN, key_agent or agent)
    return key, encode_batch(tick, np.asarray(robots, dtype=np.int64), rows, agent)


def test_an_agents_commands_are_judged_row_by_row_by_the_same_rules():
    col = Collector(RUN, 0, 2, claims())
    assert [e.reason for e in col.offer_batch(*batch([0, 1]))] == []
    assert not col.complete and col.held().tolist() == [2]
    errors = col.offer_batch(*batch([2, 0], agent="a1"))  # robot 2 is a2's, robot 0 answered already
    assert [e.reason for e in errors] == [Rejection.NOT_CLAIMANT, Rejection.WRONG_TICK]
    assert all(e.key == keys.agent_commands(RUN, "a1") for e in errors)
    assert [e.reason for e in col.offer_batch(*batch([2], agent="a2"))] == [] and col.complete
    np.testing.assert_array_equal(col.steps, [[0.1, 0.2]] * 3)


def test_an_agents_commands_reject_each_bad_row_alone():
    col = Collector(RUN, 0, 2, claims())
    steps = [[np.nan, 0.0], [0.3, 0.4], [0.0, 0.0]]
    assert [e.reason for e in col.offer_batch(*batch([0, 1, 7], steps=steps))] == [
        Rejection.NON_FINITE,
        Rejection.UNKNOWN_ROBOT,
    ]
    assert col.held().tolist() == [0, 2]
    np.testing.assert_array_equal(col.steps[1], [0.3, 0.4])
    assert [e.reason for e in col.offer_batch(*batch([0], tick=1))] == [Rejection.WRONG_TICK]


def test_an_agents_commands_that_are_no_such_message_are_rejected_whole():
    col = Collector(RUN, 0, 2, claims())
    key = keys.agent_commands(RUN, "a1")
    good = batch([0])[1]
    cases = [
        (batch([0], key_agent="a2"), Rejection.SCHEMA),  # a1 names itself on a2's key
        ((key, b"\x00\x01"), Rejection.UNDECODABLE),
        ((key, encode_batch(0, np.array([0, 1]), np.zeros((1, 2)), "a1")), Rejection.SCHEMA),
        ((key, encode_batch(0, np.array([0]), np.zeros((1, 3)), "a1")), Rejection.SCHEMA),
        (("tether/other/agent/a1/commands", good), Rejection.UNKNOWN_KEY),
    ]
    for (k, payload), reason in cases:
        assert [e.reason for e in col.offer_batch(k, payload)] == [reason], (k, reason)
    assert col.held().tolist() == [0, 1, 2]


def test_judge_takes_a_robots_own_commands_and_agents_in_the_order_they_came():
    col = Collector(RUN, 0, 2, claims())
    errors = col.judge([sample(0, step=(0.5, 0.5)), batch([0, 1]), sample(2, agent="a2")])
    assert [e.reason for e in errors] == [Rejection.WRONG_TICK]  # robot 0's own came first
    assert col.complete
    np.testing.assert_array_equal(col.steps, [[0.5, 0.5], [0.1, 0.2], [0.1, 0.2]])
