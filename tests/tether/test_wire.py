import math

import msgpack
import numpy as np
import pytest

from tether.errors import WireError
from tether.wire import AgentStats, Command, Reading, Rejection, RunInfo, State, Status, keys
from tether.wire.codec import pack


def test_reading_round_trip_2d_and_3d():
    for dim in (2, 3):
        r = Reading(
            7, dim, np.array([1.0, 2.5]), np.arange(2 * (dim - 1), dtype=float).reshape(2, dim - 1), np.eye(dim)[0]
        )
        back = Reading.decode(r.encode())
        assert back.tick == 7 and back.dim == dim
        np.testing.assert_array_equal(back.ranges, r.ranges)
        np.testing.assert_array_equal(back.bearings, r.bearings)
        np.testing.assert_array_equal(back.goal, r.goal)


def test_reading_without_goal_and_empty():
    back = Reading.decode(Reading(0, 2, np.zeros(0), np.zeros((0, 1))).encode())
    assert back.goal is None and back.ranges.shape == (0,) and back.bearings.shape == (0, 1)


def test_arrays_travel_as_little_endian_float64_bytes():
    raw = msgpack.unpackb(Command(3, np.array([0.5, -1.0]), "a1").encode())
    assert raw["v"] == 1 and raw["kind"] == "command"
    assert raw["step"] == np.array([0.5, -1.0], dtype="<f8").tobytes()


def test_other_messages_round_trip():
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
        (b"\xc1garbage", Rejection.UNDECODABLE),
        (msgpack.packb([1, 2]), Rejection.UNDECODABLE),
        (msgpack.packb({"v": 99, "kind": "command"}), Rejection.VERSION),
        (pack("reading", {"tick": 1, "dim": 2, "step": b""}), Rejection.SCHEMA),
        (pack("command", {"tick": 1, "dim": 2, "agent": "a"}), Rejection.SCHEMA),
        (pack("command", {"tick": 1, "dim": 4, "step": b"", "agent": "a"}), Rejection.SCHEMA),
        (pack("command", {"tick": 1, "dim": 2, "step": b"123", "agent": "a"}), Rejection.SCHEMA),
        (pack("command", {"tick": -1, "dim": 2, "step": np.zeros(2).tobytes(), "agent": "a"}), Rejection.SCHEMA),
        (pack("command", {"tick": True, "dim": 2, "step": np.zeros(2).tobytes(), "agent": "a"}), Rejection.SCHEMA),
        (
            pack("command", {"tick": 1, "dim": 2, "step": np.array([math.nan, 0]).tobytes(), "agent": "a"}),
            Rejection.NON_FINITE,
        ),
        (
            pack("command", {"tick": 1, "dim": 2, "step": np.array([math.inf, 0]).tobytes(), "agent": "a"}),
            Rejection.NON_FINITE,
        ),
    ],
)
def test_bad_commands_are_typed_rejections(payload, reason):
    with pytest.raises(WireError) as err:
        Command.decode(payload)
    assert err.value.reason == reason


def test_reading_rows_must_agree():
    payload = pack("reading", {"tick": 0, "dim": 2, "ranges": np.ones(2).tobytes(), "bearings": np.ones(3).tobytes()})
    with pytest.raises(WireError) as err:
        Reading.decode(payload)
    assert err.value.reason == Rejection.SCHEMA


def test_keys_separate_roles_and_parse_back():
    run, rid = "demo", keys.rid(7, 32)
    assert rid == "r007" and keys.rid(7, 10000) == "r0007"
    assert keys.reading(run, rid) == "tether/demo/robot/r007/reading"
    assert keys.parse(keys.reading(run, rid)) == (run, "reading", rid)
    assert keys.parse(keys.command(run, rid)) == (run, "command", rid)
    assert keys.parse(keys.claim(run, rid, "a1")) == (run, "claim", rid)
    assert keys.parse(keys.state(run)) == (run, "state", "")
    assert keys.parse(keys.agent_stats(run, "a1")) == (run, "stats", "a1")
    assert keys.parse("tether/demo/robot/r007/other") is None
    assert keys.parse("elsewhere/demo/world/state") is None
    assert keys.robot_index("r007") == 7 and keys.robot_index("x7") is None


@pytest.mark.parametrize("bad", ["", "a/b", "a*", "a b", "x" * 65, "$x"])
def test_run_names_are_single_chunks(bad):
    with pytest.raises(ValueError):
        keys.check_run(bad)
