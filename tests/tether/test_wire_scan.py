"""The compiled fast path of the per-robot messages (`tether.wire.scan`) against the reference:
the encoder writes msgpack's own bytes, and a batch decodes exactly as each message would through
the reference decoder (`_reading`, `_command`) alone, whatever the scanner leaves to it."""

from __future__ import annotations

import struct

import msgpack
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tether import readings as values
from tether.errors import WireError
from tether.readings import Readings
from tether.wire import decode_commands, decode_readings, encode_command, encode_commands, encode_readings, scan
from tether.wire.robots import _command, _reading

FAST = settings(max_examples=150, deadline=None)


@st.composite
def readings(draw, dim: int) -> Readings:
    parts = []
    for _ in range(draw(st.integers(0, 6))):
        rows = draw(st.sampled_from([0, 1, 2, 5, 40]))  # 40 rows: a bin16 of ranges in 3D bearings
        ranges = np.abs(np.array(draw(st.lists(st.floats(0, 1e6), min_size=rows, max_size=rows))))
        bearings = np.array(draw(st.lists(st.floats(-7, 7), min_size=rows * (dim - 1), max_size=rows * (dim - 1))))
        goal = draw(st.none() | st.just(np.eye(dim)[0]))
        parts.append(Readings.one(ranges, bearings.reshape(rows, dim - 1), goal=goal, dim=dim))
    return Readings.concat(parts, dim)


def reference_bytes(tick: int, readings: Readings, b: int) -> bytes:
    lo, hi = readings.offsets[b], readings.offsets[b + 1]
    body = {
        "v": 1,
        "kind": "reading",
        "tick": tick,
        "dim": readings.dim,
        "ranges": readings.ranges[lo:hi].astype("<f8").tobytes(),
        "bearings": readings.bearings[lo:hi].astype("<f8").tobytes(),
    }
    if readings.leaders[b]:
        body["goal"] = readings.goals[b].astype("<f8").tobytes()
    return msgpack.packb(body, use_bin_type=True)


@FAST
@given(
    data=st.data(),
    dim=st.sampled_from([2, 3]),
    tick=st.sampled_from([0, 1, 127, 128, 255, 256, 65535, 65536, 2**32 - 1, 2**32, 2**63 - 1]),
)
def test_the_encoder_writes_msgpack_s_own_bytes(data, dim, tick):
    batch = data.draw(readings(dim))
    assert encode_readings(tick, batch) == [reference_bytes(tick, batch, b) for b in range(len(batch))]


def f8(values) -> bytes:
    return np.asarray(values, dtype="<f8").tobytes()


def variants(body: dict) -> list[bytes]:
    """The same map written in ways msgpack accepts but the encoders never use, and broken ones."""
    packed = msgpack.packb(body, use_bin_type=True)
    order = dict(reversed(list(body.items())))
    out = [
        packed,
        msgpack.packb(order, use_bin_type=True),
        packed + b"\x00",
        packed[:-1],
        msgpack.packb({**body, "extra": [1, 2]}, use_bin_type=True),
        msgpack.packb({**body, "goal": None}, use_bin_type=True),
        msgpack.packb({**body, "tick": True}, use_bin_type=True),
        msgpack.packb({**body, "tick": -1}, use_bin_type=True),
        msgpack.packb({**body, "v": 1.0}, use_bin_type=True),
        msgpack.packb({**body, "kind": b"reading"}, use_bin_type=True),
        msgpack.packb({**body, "agent": "é"}, use_bin_type=True),
        msgpack.packb({**body, "dim": 5}, use_bin_type=True),
    ]
    tick = body.get("tick", 0)
    if isinstance(tick, int) and 0 <= tick < 128:  # the tick as a uint16: not the shortest form
        head = packed.index(b"\xa4tick") + 5
        out.append(packed[:head] + b"\xcd" + struct.pack(">H", tick) + packed[head + 1 :])
    with_str8 = packed.replace(b"\xa4kind\xa7", b"\xa4kind\xd9\x07", 1)
    out.append(with_str8)
    out.append(b"\xde\x00" + bytes([len(body)]) + packed[1:])  # a map16 header
    return out


def messages(kind: str, dim: int, rng: np.random.Generator) -> list[bytes]:
    out = []
    for rows in (0, 1, 3):
        if kind == "reading":
            body = {
                "v": 1,
                "kind": "reading",
                "tick": int(rng.integers(0, 300)),
                "dim": dim,
                "ranges": f8(rng.uniform(-1, 12, rows)),
                "bearings": f8(rng.uniform(-3, 3, rows * (dim - 1))),
            }
            if rows == 1:
                body["goal"] = f8(np.eye(dim)[1])
            if rows == 3:
                body["ranges"] = f8([1.0, np.nan, 2.0])
        else:
            step = rng.uniform(-1, 1, dim)
            if rows == 3:
                step[0] = np.inf
            body = {
                "v": 1,
                "kind": "command",
                "tick": int(rng.integers(0, 300)),
                "dim": dim,
                "step": f8(step),
                "agent": "a" + str(rows),
            }
        out += variants(body)
    return out


def alone_reading(payload: bytes, dim: int):
    """The reference's decision on one reading: (tick, ranges, bearings, goal) or (reason, text)."""
    try:
        tick, r, b, g = _reading(payload, dim)
    except WireError as exc:
        return exc.reason, str(exc)
    ranges, bearings = np.frombuffer(r, "<f8"), np.frombuffer(b, "<f8").reshape(-1, dim - 1)
    goal = np.zeros(dim) if g is None else np.frombuffer(g, "<f8")
    problem = values.problems(np.array([0, len(ranges)]), ranges, bearings, goal[None])[0]
    if problem is not None:
        return "rejected", problem
    return tick, ranges.tolist(), bearings.tolist(), goal.tolist(), g is not None


def alone_command(payload: bytes, dim: int):
    try:
        tick, step, agent = _command(payload, dim)
    except WireError as exc:
        return exc.reason, str(exc)
    return tick, np.frombuffer(step, "<f8").tolist(), agent


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), dim=st.sampled_from([2, 3]), data=st.data())
def test_a_batch_of_readings_decodes_as_each_message_alone(seed, dim, data):
    pool = messages("reading", dim, np.random.default_rng(seed))
    batch = data.draw(st.lists(st.sampled_from(pool), max_size=24))
    got = decode_readings(batch, dim)
    decided = {}
    for row, i in enumerate(got.index):
        one = got.readings.reading(row)
        decided[i] = (
            got.ticks[row],
            one.ranges.tolist(),
            one.bearings.tolist(),
            one.goals[0].tolist(),
            bool(one.leaders[0]),
        )
    for i, exc in got.errors.items():
        decided[i] = (exc.reason, str(exc))
    for i, payload in enumerate(batch):
        expected = alone_reading(payload, dim)
        if expected[0] == "rejected":
            assert got.errors[i].reason in ("non-finite", "schema") and expected[1] in str(got.errors[i])
        else:
            assert decided[i] == expected, (i, payload)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), dim=st.sampled_from([2, 3]), data=st.data())
def test_a_batch_of_commands_decodes_as_each_message_alone(seed, dim, data):
    pool = messages("command", dim, np.random.default_rng(seed)) + [encode_command(4, np.ones(dim), "b")]
    batch = data.draw(st.lists(st.sampled_from(pool), max_size=24))
    got = decode_commands(batch, dim)
    decided = {
        i: (tick, step.tolist(), agent) for i, tick, step, agent in zip(got.index, got.ticks, got.steps, got.agents)
    }
    decided.update({i: (exc.reason, str(exc)) for i, exc in got.errors.items()})
    assert sorted(decided) == list(range(len(batch)))
    for i, payload in enumerate(batch):
        assert decided[i] == alone_command(payload, dim), (i, payload)


def test_the_scanner_reads_the_encoders_messages_itself():
    """Every message our encoders write takes the fast path (none is left to the reference)."""
    rng = np.random.default_rng(1)
    for dim in (2, 3):
        batch = Readings.concat(
            [
                Readings.one(
                    rng.uniform(0, 12, n),
                    rng.uniform(-3, 3, (n, dim - 1)),
                    dim=dim,
                    goal=np.eye(dim)[0] if n == 2 else None,
                )
                for n in (0, 2, 7, 40)
            ],
            dim,
        )
        for tick in (0, 200, 70_000, 2**40):
            payloads = encode_readings(tick, batch)
            ends = np.concatenate([[0], np.cumsum([len(p) for p in payloads])])
            ticks, _ = scan.scan_readings(np.frombuffer(b"".join(payloads), np.uint8), ends, dim)
            assert ticks.tolist() == [tick] * len(batch)
            commands = [encode_command(tick, rng.uniform(-1, 1, dim), agent) for agent in ("a1", "a1", "zz", "a1")]
            ends = np.concatenate([[0], np.cumsum([len(p) for p in commands])])
            ticks, _, same = scan.scan_commands(np.frombuffer(b"".join(commands), np.uint8), ends, dim)
            assert ticks.tolist() == [tick] * 4 and same.tolist() == [False, True, False, False]


@FAST
@given(
    dim=st.sampled_from([2, 3]),
    agent=st.text(min_size=1, max_size=300),
    ticks=st.lists(st.integers(0, 2**63 - 1), max_size=8),
    seed=st.integers(0, 1000),
)
def test_commands_are_written_as_msgpack_writes_them(dim, agent, ticks, seed):
    steps = np.random.default_rng(seed).normal(size=(len(ticks), dim))
    assert encode_commands(ticks, steps, agent) == [encode_command(t, s, agent) for t, s in zip(ticks, steps)]
