"""The per-robot messages: readings and commands, encoded and decoded a batch at a time, each
message judged on its own merits."""

import math

import msgpack
import numpy as np
import pytest

from tether.errors import WireError
from tether.model import initial, observation, setup
from tether.readings import Readings
from tether.scenario import resolve
from tether.wire import (
    Rejection,
    decode_batch,
    decode_commands,
    decode_readings,
    encode_batch,
    encode_command,
    encode_readings,
)


def f8(*values) -> bytes:
    return np.array(values, dtype="<f8").tobytes()


def reading(**fields) -> bytes:
    return msgpack.packb({"v": 1, "kind": "reading", **fields}, use_bin_type=True)


def command(**fields) -> bytes:
    return msgpack.packb({"v": 1, "kind": "command", **fields}, use_bin_type=True)


def sensed(name: str = "paper"):
    scenario = resolve(name)
    world = setup(scenario)
    return scenario, observation(world, initial(scenario, world)).readings


@pytest.mark.parametrize("name", ["paper", "paper-3d"])
def test_a_tick_s_readings_round_trip_bit_for_bit(name):
    scenario, readings = sensed(name)
    payloads = encode_readings(7, readings)
    assert len(payloads) == scenario.robots
    back = decode_readings(payloads, scenario.dim)
    assert back.errors == {} and back.index == list(range(scenario.robots)) and back.ticks == [7] * scenario.robots
    for name_ in ("offsets", "ranges", "bearings", "goals", "leaders"):
        np.testing.assert_array_equal(getattr(back.readings, name_), getattr(readings, name_))
    leader = int(np.flatnonzero(readings.leaders)[0])
    raw = msgpack.unpackb(payloads[leader])
    assert raw["goal"] == readings.goals[leader].astype("<f8").tobytes()
    assert all("goal" not in msgpack.unpackb(p) for k, p in enumerate(payloads) if k != leader)


def test_arrays_travel_as_little_endian_float64_bytes():
    raw = msgpack.unpackb(encode_command(3, np.array([0.5, -1.0]), "a1"))
    assert raw == {"v": 1, "kind": "command", "tick": 3, "dim": 2, "step": f8(0.5, -1.0), "agent": "a1"}


MALFORMED = [
    (b"\xc1 not msgpack", Rejection.UNDECODABLE),
    (msgpack.packb([1, 2, 3]), Rejection.UNDECODABLE),
    (msgpack.packb({"v": 2, "kind": "reading"}), Rejection.VERSION),
    (command(tick=1, dim=2, step=f8(0, 0), agent="a"), Rejection.SCHEMA),  # a command on a reading key
    (reading(tick=1, dim=2, ranges=f8(1.0, 2.0), bearings=f8(0.1)), Rejection.SCHEMA),  # rows do not match
    (reading(tick=1, dim=2, ranges=f8(1.0, math.nan), bearings=f8(0.1, 0.2)), Rejection.NON_FINITE),
    (reading(tick=1, dim=2, ranges=f8(1.0, -2.0), bearings=f8(0.1, 0.2)), Rejection.SCHEMA),
    (reading(tick=1, dim=2, ranges=f8(1.0), bearings=f8(math.inf)), Rejection.NON_FINITE),
    (reading(tick=1, dim=2, ranges=f8(1.0), bearings=f8(0.1), goal=f8(1.0, math.nan)), Rejection.NON_FINITE),
    (reading(tick=1, dim=2, ranges=f8(1.0, -1.0), bearings=f8(0.1, 0.2), goal=f8(1.0, math.nan)), Rejection.NON_FINITE),
    (reading(tick=1, dim=2, ranges=f8(1.0), bearings=f8(0.1), goal=f8(1.0)), Rejection.SCHEMA),
    (reading(tick=-1, dim=2, ranges=f8(1.0), bearings=f8(0.1)), Rejection.SCHEMA),
    (reading(tick=True, dim=2, ranges=f8(1.0), bearings=f8(0.1)), Rejection.SCHEMA),
    (reading(tick=1.0, dim=2, ranges=f8(1.0), bearings=f8(0.1)), Rejection.SCHEMA),
    (reading(tick=1, dim=2.0, ranges=f8(1.0), bearings=f8(0.1)), Rejection.SCHEMA),
    (reading(tick=1, dim=4, ranges=f8(1.0), bearings=f8(0.1)), Rejection.SCHEMA),
    (reading(tick=1, dim=3, ranges=f8(1.0), bearings=f8(0.1, 0.2)), Rejection.SCHEMA),  # 3D in a 2D run
    (reading(tick=1, dim=2, ranges="text", bearings=f8(0.1)), Rejection.SCHEMA),
    (reading(tick=1, dim=2, ranges=f8(1.0)[:5], bearings=f8(0.1)), Rejection.SCHEMA),
    (reading(dim=2, ranges=f8(1.0), bearings=f8(0.1)), Rejection.SCHEMA),
]
ACCEPTED = [
    reading(tick=1, dim=2, ranges=b"", bearings=b""),  # no neighbours
    reading(tick=1, dim=2, ranges=f8(1.0), bearings=f8(0.1), goal=None),  # an explicit null goal
    reading(tick=3, dim=2, ranges=f8(0.0, 5.5), bearings=f8(-3.0, 3.0), goal=f8(0.6, 0.8), extra="ignored"),
]


def test_every_malformed_reading_is_rejected_by_reason_and_only_it():
    _, readings = sensed()
    good = encode_readings(0, readings)
    payloads = good + [p for p, _ in MALFORMED] + ACCEPTED
    order = np.random.default_rng(5).permutation(len(payloads))
    decoded = decode_readings([payloads[i] for i in order], 2)
    reasons = {int(order[j]): exc.reason for j, exc in decoded.errors.items()}
    assert reasons == {len(good) + k: reason for k, (_, reason) in enumerate(MALFORMED)}
    assert len(decoded.readings) == len(good) + len(ACCEPTED) == len(decoded.index)
    alone = [decode_readings([payloads[i]], 2) for i in order]
    for b, j in enumerate(decoded.index):  # each accepted reading decodes as it does by itself
        single = alone[j].readings
        np.testing.assert_array_equal(decoded.readings.reading(b).ranges, single.ranges)
        np.testing.assert_array_equal(decoded.readings.reading(b).goals, single.goals)
        assert decoded.ticks[b] == alone[j].ticks[0]


def test_an_empty_batch_and_a_batch_of_errors():
    assert len(decode_readings([], 3).readings) == 0 and len(decode_commands([], 3).steps) == 0
    decoded = decode_readings([p for p, _ in MALFORMED], 2)
    assert sorted(decoded.errors) == list(range(len(MALFORMED))) and len(decoded.readings) == 0


BAD_COMMANDS = [
    (b"\xc1", Rejection.UNDECODABLE),
    (msgpack.packb({"v": 1, "kind": "reading", "tick": 1}), Rejection.SCHEMA),
    (command(tick=1, dim=2, step=f8(1.0, math.nan), agent="a"), Rejection.NON_FINITE),
    (command(tick=1, dim=2, step=f8(math.inf, 0.0), agent="a"), Rejection.NON_FINITE),
    (command(tick=1, dim=2, step=f8(1.0), agent="a"), Rejection.SCHEMA),  # one number short
    (command(tick=-1, dim=2, step=f8(1.0, 0.0), agent="a"), Rejection.SCHEMA),
    (command(tick=True, dim=2, step=f8(1.0, 0.0), agent="a"), Rejection.SCHEMA),
    (command(tick=1, dim=2.0, step=f8(1.0, 0.0), agent="a"), Rejection.SCHEMA),
    (command(tick=1, dim=2, step=f8(1.0, 0.0), agent=7), Rejection.SCHEMA),
    (command(tick=1, dim=2, step=f8(1.0, 0.0)), Rejection.SCHEMA),  # no agent
    (command(tick=1, dim=3, step=f8(1.0, 0.0, 2.0), agent="a"), Rejection.SCHEMA),  # 3D in a 2D run
]


def test_commands_decode_into_rows_and_bad_ones_are_rejected_by_reason():
    rng = np.random.default_rng(2)
    steps = rng.normal(size=(40, 2))
    good = [encode_command(t, steps[t], f"a{t % 3}") for t in range(40)]
    odd = command(tick=0, dim=2, step=f8(-0.0, 5e-324), agent="", extra=1)
    payloads = good + [p for p, _ in BAD_COMMANDS] + [odd]
    order = rng.permutation(len(payloads))
    decoded = decode_commands([payloads[i] for i in order], 2)
    assert {int(order[j]): e.reason for j, e in decoded.errors.items()} == {
        40 + k: reason for k, (_, reason) in enumerate(BAD_COMMANDS)
    }
    for b, j in enumerate(decoded.index):
        i = int(order[j])
        expected = steps[i] if i < 40 else np.array([-0.0, 5e-324])
        assert decoded.steps[b].tobytes() == expected.tobytes()
        assert decoded.ticks[b] == (i if i < 40 else 0) and decoded.agents[b] == (f"a{i % 3}" if i < 40 else "")


def test_readings_refuse_values_the_wire_rejects():
    with pytest.raises(ValueError, match="NaN"):
        Readings.one([1.0, math.nan], [[0.0], [1.0]])
    with pytest.raises(ValueError, match="negative"):
        Readings.one([-1.0], [[0.0]])


def test_an_agents_commands_round_trip_and_reject_a_bad_row_alone():
    steps = np.array([[0.1, -0.2], [np.inf, 0.0], [0.0, 0.3]])
    batch = decode_batch(encode_batch(7, np.array([4, 0, 2]), steps, "a1"), 2)
    assert (batch.tick, batch.agent, batch.robots.tolist()) == (7, "a1", [4, 0, 2])
    assert batch.robots.dtype == np.int64 and batch.steps.tolist()[::2] == [[0.1, -0.2], [0.0, 0.3]]
    assert {m: e.reason for m, e in batch.errors.items()} == {1: Rejection.NON_FINITE}
    empty = decode_batch(encode_batch(0, np.zeros(0, dtype=np.int64), np.zeros((0, 3)), "a1"), 3)
    assert empty.steps.shape == (0, 3) and not empty.errors


@pytest.mark.parametrize(
    "change, reason",
    [
        ({"v": 2}, Rejection.VERSION),
        ({"kind": "command"}, Rejection.SCHEMA),
        ({"dim": 3}, Rejection.SCHEMA),
        ({"tick": -1}, Rejection.SCHEMA),
        ({"agent": 5}, Rejection.SCHEMA),
        ({"robots": b"\x00" * 12}, Rejection.SCHEMA),
        ({"robots": b"\x00" * 16}, Rejection.SCHEMA),  # two robots, one step
        ({"steps": "none"}, Rejection.SCHEMA),
    ],
)
def test_an_agents_commands_that_are_no_such_message_are_refused_whole(change, reason):
    data = msgpack.unpackb(encode_batch(0, np.array([1]), np.zeros((1, 2)), "a1"))
    with pytest.raises(WireError) as caught:
        decode_batch(msgpack.packb({**data, **change}, use_bin_type=True), 2)
    assert caught.value.reason == reason
