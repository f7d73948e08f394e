"""What a world resumes from, on the wire and in the log: a state carries the leader's heading
(optional: an older world's state decodes without it), an info says where its world resumed the
run, and /world/state records the heading exactly."""

import numpy as np
import pytest

from tether.errors import WireError
from tether.monitor.log import tether_pb2 as pb
from tether.monitor.log import world
from tether.wire import Rejection, RunInfo, State
from tether.wire.codec import pack, to_bytes

POSITIONS = np.arange(6, dtype=float).reshape(3, 2)


def test_a_state_carries_the_leader_s_heading_and_one_without_it_still_decodes():
    heading = np.array([0.6, -0.8])
    back = State.decode(State(4, POSITIONS, 2, target=np.array([1.0, 2.0]), heading=heading).encode())
    assert back.heading.tobytes() == heading.tobytes() and back.target.tolist() == [1.0, 2.0]
    assert State.decode(State(4, POSITIONS, -1).encode()).heading is None
    old = {"tick": 4, "dim": 2, "positions": to_bytes(POSITIONS), "leader": 2, "held": b"", "held_steps": 0}
    assert State.decode(pack("state", {**old, "rejected": 0})).heading is None  # a state from before headings
    for bad, reason in ((np.zeros(4), Rejection.SCHEMA), (np.array([np.nan, 1.0]), Rejection.NON_FINITE)):
        with pytest.raises(WireError) as caught:
            State.decode(pack("state", {**old, "rejected": 0, "heading": to_bytes(bad)}))
        assert caught.value.reason == reason


def test_an_info_says_where_its_world_resumed_the_run():
    info = RunInfo("r", 3, 2, 10, 1, {"d_max": 13.0}, {"name": "x"}, "w", {"tick": 7, "log": "x.mcap"})
    assert RunInfo.decode(info.encode()) == info
    assert RunInfo.decode(RunInfo("r", 3, 2, 10, 1, {"d_max": 13.0}, {"name": "x"}).encode()).resumed == {}
    for bad in ({"tick": -1, "log": "x"}, {"tick": 3}, {"tick": 3, "log": 5}, [3]):
        data = {"run": "r", "robots": 3, "dim": 2, "ticks": 10, "seed": 1, "params": {}, "scenario": {}}
        with pytest.raises(WireError, match=r"resumed|tick"):
            RunInfo.decode(pack("info", {**data, "resumed": bad}))


def test_the_log_records_the_heading_bit_for_bit():
    heading = np.array([np.nextafter(0.6, 1.0), -0.8])
    record = pb.WorldState.FromString(world.state(State(4, POSITIONS, 2, heading=heading)).SerializeToString())
    assert world.heading(record).tobytes() == heading.tobytes() and world.target_of(record) is None
    assert world.heading(pb.WorldState.FromString(world.state(State(4, POSITIONS, -1)).SerializeToString())) is None
