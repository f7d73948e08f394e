"""The wire's keys and its messages besides the per-robot ones (tests/tether/test_wire_robots.py)."""

import numpy as np
import pytest

from tether.errors import WireError
from tether.wire import AgentStats, Rejection, RunInfo, State, Status, keys
from tether.wire.codec import pack


def test_messages_round_trip():
    s = State(4, np.arange(6, dtype=float).reshape(3, 2), 2, np.array([1]), 5, 1)
    back = State.decode(s.encode())
    np.testing.assert_array_equal(back.positions, s.positions)
    assert (back.tick, back.leader, back.held.tolist(), back.held_steps, back.rejected) == (4, 2, [1], 5, 1)
    st = Status("done", 10, 10, 3, 2, {"wrong-tick": 1}, "", 1.5)
    assert Status.decode(st.encode()) == st
    info = RunInfo("r", 3, 2, 10, 1, {"d_max": 13.0}, {"name": "x"})
    assert RunInfo.decode(info.encode()) == info
    a = AgentStats("a1", [0, 1], 5, 5, {})
    assert AgentStats.decode(a.encode()) == a


@pytest.mark.parametrize(
    "payload, reason",
    [
        (
            pack(
                "state",
                {"tick": 1, "dim": 2, "positions": b"123", "leader": 0, "held": b"", "held_steps": 0, "rejected": 0},
            ),
            Rejection.SCHEMA,
        ),
        (
            pack(
                "state",
                {
                    "tick": 1,
                    "dim": 2,
                    "positions": np.array([np.nan, 0]).tobytes(),
                    "leader": 0,
                    "held": b"",
                    "held_steps": 0,
                    "rejected": 0,
                },
            ),
            Rejection.NON_FINITE,
        ),
        (
            pack(
                "status",
                {
                    "phase": "lost",
                    "tick": 0,
                    "ticks": 1,
                    "live": 0,
                    "held_steps": 0,
                    "rejected": {},
                    "reason": "",
                    "seconds": 0.0,
                },
            ),
            Rejection.SCHEMA,
        ),
        (pack("stats", {"agent": "a"}), Rejection.SCHEMA),
    ],
)
def test_bad_messages_are_typed_rejections(payload, reason):
    kind = {"state": State, "status": Status, "stats": AgentStats}
    import msgpack

    cls = kind[msgpack.unpackb(payload)["kind"]]
    with pytest.raises(WireError) as err:
        cls.decode(payload)
    assert err.value.reason == reason


def test_keys_separate_roles_and_parse_back():
    run, rid = "demo", keys.rid(7, 32)
    assert rid == "r007" and keys.rid(7, 10000) == "r0007"
    assert keys.reading(run, rid) == "tether/demo/robot/g0/r007/reading"
    assert keys.command(run, keys.rid(5000, 10000)) == "tether/demo/robot/g19/r5000/command"
    assert keys.parse(keys.reading(run, rid)) == keys.Key(run, keys.Kind.READING, rid, 7)
    assert keys.parse(keys.command(run, rid)) == keys.Key(run, keys.Kind.COMMAND, rid, 7)
    assert keys.parse(keys.claim(run, rid, "a1")) == keys.Key(run, keys.Kind.CLAIM, rid, 7, "a1")
    assert keys.parse(keys.state(run)) == keys.Key(run, keys.Kind.STATE)
    assert keys.parse(keys.agent_stats(run, "a1")) == keys.Key(run, keys.Kind.STATS, name="a1")
    assert keys.parse(keys.agent_commands(run, "a1")) == keys.Key(run, keys.Kind.COMMANDS, name="a1")
    assert keys.parse(keys.monitor(run, "m1")) == keys.Key(run, keys.Kind.MONITOR, name="m1")
    assert keys.parse(keys.target(run, "m1")) == keys.Key(run, keys.Kind.TARGET, name="m1")
    assert keys.parse(keys.adopter(run, "a1")) == keys.Key(run, keys.Kind.ADOPTER, name="a1")
    assert keys.parse("tether/demo/robot/g0/r007/other") is None
    assert keys.parse("tether/demo/robot/r007/reading") is None  # no group
    assert keys.parse("tether/demo/robot/g1/r007/reading") is None  # another's group
    assert keys.parse("tether/demo/robot/g/r7x/command") == keys.Key(run, keys.Kind.COMMAND, "r7x", None)
    assert keys.parse("elsewhere/demo/world/state") is None
    assert keys.robot_index("r007") == 7 and keys.robot_index("x7") is None


@pytest.mark.parametrize("bad", ["", "a/b", "a*", "a b", "x" * 65, "$x", 7])
def test_names_are_single_chunks(bad):
    with pytest.raises(ValueError):
        keys.check_name(bad)


def test_info_names_the_law_and_stats_carry_its_faults():
    from tether.params import Params
    from tether.wire import AgentStats, RunInfo

    law = {"name": "pkg:flock", "version": "1.2", "params": {"gain": 0.5}}
    info = RunInfo("r", 4, 2, 10, 0, Params().to_dict(), {}, "w", {}, law, 0.5)
    again = RunInfo.decode(info.encode())
    assert again.law == law and again.deadline == 0.5
    stats = AgentStats("a", ["0"], 3, 3, {}, {}, {"raised": 4})
    assert AgentStats.decode(stats.encode()).law_faults == {"raised": 4}


def test_the_open_group_s_messages_round_trip_and_bad_ones_are_rejected():
    """§VII: a state's departed robots, an info's robots that ever were, a request and a decision."""
    from tether.wire import GroupChange, GroupRequest

    present = np.array([True, False, True, True])
    back = State.decode(State(7, np.zeros((4, 2)), 0, present=present).encode())
    assert back.present.tolist() == present.tolist()
    assert State.decode(State(7, np.zeros((4, 2)), 0).encode()).present is None
    with pytest.raises(WireError, match="departed"):
        State.decode(pack("state", {**_state_fields(), "departed": np.array([9], "<i8").tobytes()}))
    info = RunInfo("r", 3, 2, 10, 1, {"d_max": 13.0}, {"name": "x"}, total=5, departed=(1, 4))
    assert RunInfo.decode(info.encode()) == info and info.known == 5
    with pytest.raises(WireError, match="total"):
        RunInfo.decode(RunInfo("r", 3, 2, 10, 1, {"d_max": 13.0}, {}, total=5, departed=(5,)).encode())
    join = GroupRequest("join", np.array([1.0, 2.0]), source="cli")
    got = GroupRequest.decode(join.encode())
    assert (got.kind, got.position.tolist(), got.source) == ("join", [1.0, 2.0], "cli")
    leave = GroupRequest.decode(GroupRequest("leave", robot=3, split=True).encode())
    assert (leave.kind, leave.robot, leave.split) == ("leave", 3, True)
    with pytest.raises(WireError):
        GroupRequest.decode(pack("group_request", {"request": "stay", "position": b"", "robot": 1, "split": False}))
    change = GroupChange(5, "leave", False, 99, np.zeros(0), "unknown_robot", "no robot 99", "cli", 10, 9)
    again = GroupChange.decode(change.encode())
    assert (again.tick, again.robot, again.reason, again.members) == (5, 99, "unknown_robot", 9)
    with pytest.raises(WireError):  # an applied decision names a robot of the run
        GroupChange.decode(GroupChange(5, "join", True, 10, np.zeros(2), "", "", "", 10, 10).encode())
    assert keys.parse(keys.request("r", "cli")).kind == keys.Kind.REQUEST
    assert keys.parse(keys.regrouped("r")).kind == keys.Kind.REGROUP


def _state_fields() -> dict:
    return {
        "tick": 1,
        "dim": 2,
        "positions": np.zeros((2, 2)).tobytes(),
        "leader": -1,
        "held": b"",
        "held_steps": 0,
        "rejected": 0,
        "target": b"",
        "heading": b"",
    }


def test_a_monitors_recorded_tick_round_trips_and_is_checked():
    from tether.wire import Recorded

    assert Recorded.decode(Recorded(17).encode()) == Recorded(17)
    key = keys.parse(keys.recorded("r", "m1"))
    assert key is not None and (key.kind, key.name) == (keys.Kind.RECORDED, "m1")
    for bad, reason in [
        (pack("recorded", {"tick": -1}), Rejection.SCHEMA),
        (pack("recorded", {"tick": True}), Rejection.SCHEMA),
        (pack("status", {"tick": 1}), Rejection.SCHEMA),
        (b"\xc1", Rejection.UNDECODABLE),
    ]:
        with pytest.raises(WireError) as exc:
            Recorded.decode(bad)
        assert exc.value.reason == reason
