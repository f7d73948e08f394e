"""The batched reading codecs agree with the one-message codecs, byte for byte and error for error."""

import math

import msgpack
import numpy as np
import pytest
from world.model import initial, observation, setup

from tether.errors import WireError
from tether.scenario import resolve
from tether.wire import Command, Reading
from tether.wire.batch import decode_commands, decode_readings, encode_readings


def tick_readings(name: str = "paper", **overrides):
    scenario = resolve(name, **overrides)
    world = setup(scenario)
    state = initial(scenario, world)
    sensed = observation(world, state)
    return scenario, world, sensed


@pytest.mark.parametrize("name", ["paper", "paper-3d"])
def test_encoded_readings_are_those_of_reading_encode(name):
    scenario, world, sensed = tick_readings(name)
    obs = sensed.observation
    batch = encode_readings(0, scenario.dim, obs.offsets, obs.ranges, obs.bearings, sensed.goal, world.leader)
    assert batch == [sensed.reading(i, 0, world.leader).encode() for i in range(scenario.robots)]


def pack(**fields) -> bytes:
    return msgpack.packb({"v": 1, "kind": "reading", **fields}, use_bin_type=True)


def f8(*values) -> bytes:
    return np.array(values, dtype="<f8").tobytes()


MALFORMED = [
    b"\xc1 not msgpack",
    msgpack.packb([1, 2, 3]),
    msgpack.packb({"v": 2, "kind": "reading"}),
    pack(tick=1, dim=2, ranges=f8(1.0, 2.0), bearings=f8(0.1)),  # rows do not match
    pack(tick=1, dim=2, ranges=f8(1.0, math.nan), bearings=f8(0.1, 0.2)),  # NaN range
    pack(tick=1, dim=2, ranges=f8(1.0, -2.0), bearings=f8(0.1, 0.2)),  # negative range
    pack(tick=1, dim=2, ranges=f8(1.0), bearings=f8(math.inf)),  # inf bearing
    pack(tick=1, dim=2, ranges=f8(1.0), bearings=f8(0.1), goal=f8(1.0, math.nan)),
    pack(tick=1, dim=2, ranges=f8(1.0), bearings=f8(0.1), goal=f8(1.0)),  # goal of the wrong width
    pack(tick=-1, dim=2, ranges=f8(1.0), bearings=f8(0.1)),
    pack(tick=True, dim=2, ranges=f8(1.0), bearings=f8(0.1)),
    pack(tick=1.0, dim=2, ranges=f8(1.0), bearings=f8(0.1)),
    pack(tick=1, dim=2.0, ranges=f8(1.0), bearings=f8(0.1)),
    pack(tick=1, dim=4, ranges=f8(1.0), bearings=f8(0.1)),
    pack(tick=1, dim=3, ranges=f8(1.0), bearings=f8(0.1, 0.2)),  # a 3D reading in a 2D run
    pack(tick=1, dim=2, ranges="text", bearings=f8(0.1)),
    pack(tick=1, dim=2, ranges=f8(1.0)[:5], bearings=f8(0.1)),
]
ACCEPTED = [
    pack(tick=1, dim=2, ranges=b"", bearings=b""),  # no neighbours
    pack(tick=1, dim=2, ranges=f8(1.0), bearings=f8(0.1), goal=None),  # an explicit null goal
    pack(tick=3, dim=2, ranges=f8(0.0, 5.5), bearings=f8(-3.0, 3.0), goal=f8(0.6, 0.8)),
]


def alone(payload: bytes, dim: int):
    try:
        reading = Reading.decode(payload)
    except WireError as exc:
        return ("error", exc.reason, exc.detail)
    if reading.dim != dim:
        return ("error", "schema", f"reading is {reading.dim}D in a {dim}D run")
    goal = None if reading.goal is None else reading.goal.tolist()
    return ("ok", reading.tick, reading.ranges.tolist(), reading.bearings.tolist(), goal)


def batched(payloads: list[bytes], dim: int) -> list:
    rows = decode_readings(payloads, dim)
    out = [None] * len(payloads)
    for i, exc in rows.errors.items():
        out[i] = ("error", exc.reason, exc.detail)
    for b, i in enumerate(rows.index):
        r = rows.reading(b)
        out[i] = ("ok", r.tick, r.ranges.tolist(), r.bearings.tolist(), None if r.goal is None else r.goal.tolist())
    return out


def test_decoded_rows_and_rejections_are_those_of_reading_decode():
    scenario, world, sensed = tick_readings()
    good = [sensed.reading(i, 0, world.leader).encode() for i in range(scenario.robots)]
    rng = np.random.default_rng(5)
    payloads = good + MALFORMED + ACCEPTED
    order = rng.permutation(len(payloads))
    payloads = [payloads[i] for i in order]
    expected = [alone(p, 2) for p in payloads]
    assert batched(payloads, 2) == expected
    assert sum(e[0] == "error" for e in expected) == len(MALFORMED)


def test_an_empty_batch_and_a_batch_of_errors():
    assert batched([], 2) == []
    assert [e[0] for e in batched(MALFORMED, 2)] == ["error"] * len(MALFORMED)


def command(**fields) -> bytes:
    return msgpack.packb({"v": 1, "kind": "command", **fields}, use_bin_type=True)


BAD_COMMANDS = [
    b"\xc1",
    msgpack.packb({"v": 1, "kind": "reading", "tick": 1}),
    command(tick=1, dim=2, step=f8(1.0, math.nan), agent="a"),
    command(tick=1, dim=2, step=f8(math.inf, 0.0), agent="a"),
    command(tick=1, dim=2, step=f8(1.0), agent="a"),  # one number short
    command(tick=-1, dim=2, step=f8(1.0, 0.0), agent="a"),
    command(tick=True, dim=2, step=f8(1.0, 0.0), agent="a"),
    command(tick=1, dim=2.0, step=f8(1.0, 0.0), agent="a"),
    command(tick=1, dim=2, step=f8(1.0, 0.0), agent=7),
    command(tick=1, dim=2, step=f8(1.0, 0.0)),  # no agent
]
ODD_COMMANDS = [
    command(tick=1, dim=3, step=f8(1.0, 0.0, 2.0), agent="a"),  # a 3D command in a 2D run
    command(tick=0, dim=2, step=f8(-0.0, 5e-324), agent="", extra=1),
]


def test_decoded_commands_and_rejections_are_those_of_command_decode():
    rng = np.random.default_rng(2)
    good = [Command(t, rng.normal(size=2), f"a{t % 3}").encode() for t in range(40)]
    payloads = good + BAD_COMMANDS + ODD_COMMANDS
    payloads = [payloads[i] for i in rng.permutation(len(payloads))]

    def view(c):
        return ("error", c.reason, c.detail) if isinstance(c, WireError) else ("ok", c.tick, c.step.tolist(), c.agent)

    def alone(p):
        try:
            return view(Command.decode(p))
        except WireError as exc:
            return view(exc)

    got = [view(c) for c in decode_commands(payloads, 2)]
    assert got == [alone(p) for p in payloads]
    assert sum(g[0] == "error" for g in got) == len(BAD_COMMANDS)
    assert decode_commands([], 3) == []
