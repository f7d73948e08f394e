import numpy as np
import pytest

from tether.errors import WireError
from tether.wire import Command, Rejection, keys
from world.referee import Claims, Collector

RUN = "t"


def claims(robots=3, owners=("a1", "a1", "a2")):
    c = Claims(RUN, robots)
    for i, agent in enumerate(owners):
        if agent:
            c.update(keys.claim(RUN, keys.rid(i, robots), agent), True)
    return c


def offer(col, robot, tick=0, agent="a1", step=(0.1, 0.2)):
    return col.offer(keys.command(RUN, keys.rid(robot, 3)), Command(tick, np.array(step), agent).encode())


def test_accepts_current_tick_from_the_claimant_and_holds_the_rest():
    col = Collector(RUN, 0, 2, claims())
    assert offer(col, 0) == 0
    assert not col.complete
    offer(col, 2, agent="a2")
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
    with pytest.raises(WireError) as err:
        offer(col, 0, **kwargs)
    assert err.value.reason == reason
    assert col.held().tolist() == [0, 1, 2]


def test_rejects_unknown_robots_and_garbage():
    col = Collector(RUN, 0, 2, claims())
    with pytest.raises(WireError) as err:
        col.offer(keys.command(RUN, "r099"), Command(0, np.zeros(2), "a1").encode())
    assert err.value.reason == Rejection.UNKNOWN_ROBOT
    with pytest.raises(WireError) as err:
        col.offer(keys.command(RUN, "r000"), b"\x00\x01")
    assert err.value.reason == Rejection.UNDECODABLE


def test_second_command_for_a_tick_is_rejected_and_the_first_kept():
    col = Collector(RUN, 0, 2, claims())
    offer(col, 0)
    with pytest.raises(WireError):
        offer(col, 0, step=(5.0, 5.0))
    np.testing.assert_array_equal(col.steps[0], [0.1, 0.2])


def test_robots_without_a_controller_are_not_waited_for():
    col = Collector(RUN, 0, 2, claims(owners=("a1", None, None)))
    offer(col, 0)
    assert col.complete and col.held().tolist() == [1, 2]


def test_smaller_agent_id_owns_a_contested_robot_and_leaving_releases_it():
    c = claims()
    c.update(keys.claim(RUN, "r002", "a0"), True)
    assert c.owner(2) == "a0"
    col = Collector(RUN, 0, 2, c)
    c.update(keys.claim(RUN, "r002", "a0"), False)
    c.update(keys.claim(RUN, "r002", "a2"), False)
    col.forget(2)
    assert c.owner(2) is None and c.live() == 2
    offer(col, 0)
    offer(col, 1)
    assert col.complete


def test_a_batch_is_judged_as_each_command_alone():
    good = lambda robot, agent="a1", tick=0, step=(0.1, 0.2): (  # noqa: E731
        keys.command(RUN, keys.rid(robot, 3)),
        Command(tick, np.array(step), agent).encode(),
    )
    samples = [
        good(0),
        (keys.command(RUN, "r099"), good(0)[1]),
        good(1, tick=3),
        (keys.command(RUN, "r001"), b"\x00"),
        good(0, step=(5.0, 5.0)),
        good(2, agent="a1"),
        good(2, agent="a2", step=(1.0, 2.0, 3.0)),
        (keys.command(RUN, "r001"), Command(0, np.array([np.nan, 0.0]), "a1").encode()),
        ("tether/other/command/r001", good(1)[1]),
        good(2, agent="a2"),
    ]
    alone, batch = Collector(RUN, 0, 2, claims()), Collector(RUN, 0, 2, claims())
    expected = []
    for key, payload in samples:
        try:
            alone.offer(key, payload)
        except WireError as exc:
            expected.append((exc.reason, exc.detail, exc.key))
    got = [(exc.reason, exc.detail, exc.key) for exc in batch.offer_many(samples)]
    assert got == expected and len(got) == 8
    np.testing.assert_array_equal(batch.steps, alone.steps)
    assert batch.held().tolist() == alone.held().tolist() == [1] and batch.complete == alone.complete
