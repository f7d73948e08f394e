"""Bad input, fuzzed (issue 15): every decoder of the wire (readings, commands, state, status, info,
stats, the claims' keys) and every handler that calls one (the agent's Controller, the world's
Collector and Claims, the monitor's handler) fed arbitrary bytes and well-typed-but-wrong maps:
huge and negative integers, bools for ints, NaN and inf bytes, odd byte counts, wrong dims, wrong
kinds, nested junk, oversize payloads. A decoder answers a message or a WireError with a Rejection
reason, never another exception; a handler never raises and counts every rejection by reason;
what is accepted is finite where it must be, and a handler fed junk among a clean run's traffic
ends as the clean run did.

With TETHER_RELIABILITY set, each class's tally (tried, rejected by reason, lost) is appended to
that file as one JSON line (see tests/system/test_hostile.py for the format)."""

from __future__ import annotations

import json
import math
import os
from collections import Counter

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tether import law
from tether.agents.controller import Controller
from tether.errors import WireError
from tether.model import initial, observation, setup, transition
from tether.monitor.live.handler import Monitor
from tether.monitor.log.channels import Channels
from tether.monitor.log.scene import Scene
from tether.params import Params
from tether.readings import Readings
from tether.scenario import resolve
from tether.scenario.parse import MAX_ROBOTS
from tether.wire import (
    AgentStats,
    Rejection,
    RunInfo,
    State,
    Status,
    Target,
    TargetChange,
    decode_commands,
    decode_readings,
    encode_command,
    encode_readings,
    keys,
    messages,
)
from tether.world.referee import Claims, Collector

REASONS = set(Rejection)
INT_MAX = 2**63 - 1
RUN, TICKS = "fuzz", 6
FUZZ = settings(
    max_examples=40, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True, database=None
)
SCENARIO = resolve("paper")
SCENARIO_3D = resolve("paper-3d")
N = SCENARIO.robots

# ------------------------------------------------------------------ the tally (TETHER_RELIABILITY)

TALLY: dict[str, dict] = {}


def tally(cls: str, rejected=(), tried: int = 1, lost: int = 0) -> None:
    row = TALLY.setdefault(cls, {"tried": 0, "rejected": Counter(), "lost": 0})
    row["tried"] += tried
    row["rejected"].update(rejected)
    row["lost"] += lost


@pytest.fixture(scope="module", autouse=True)
def reliability():
    yield
    path = os.environ.get("TETHER_RELIABILITY")
    if path:
        with open(path, "a") as f:
            for cls, row in sorted(TALLY.items()):
                line = {"test": "test_wire_fuzz", "class": cls, **row, "rejected": dict(row["rejected"])}
                f.write(json.dumps(line) + "\n")


def judged(cls: str, run):
    """Run `run()`; an exception (other than a WireError it returns) or a failed check is lost."""
    try:
        return run()
    except Exception:
        tally(cls, tried=0, lost=1)
        raise


# ------------------------------------------------------------------ strategies

EDGE_INTS = [0, 1, -1, 2, 3, 7, 31, 32, 2**31 - 1, 2**32, 2**53 + 1, INT_MAX, 2**63, 2**64 - 1, -(2**63)]
INTS = st.one_of(st.sampled_from(EDGE_INTS), st.integers(-(2**63), 2**64 - 1))  # all msgpack carries
FLOATS = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, -0.0, 5e-324, 1e308, -1e308]),
    st.floats(allow_nan=True, allow_infinity=True),
)


def f8(values) -> bytes:
    return np.asarray(values, dtype="<f8").tobytes()


FLOAT_BYTES = st.one_of(st.lists(FLOATS, max_size=12).map(f8), st.binary(max_size=60))  # NaN, inf, odd lengths
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    INTS,
    FLOATS,
    st.text(max_size=8),
    st.binary(max_size=24),
    st.sampled_from(["reading", "command", "state", "status", "info", "stats", "done", "aborted", "running"]),
    st.builds(msgpack.ExtType, st.integers(0, 127), st.binary(max_size=4)),
)
JUNK = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=6,
)


def packed(value) -> bytes:
    return msgpack.packb(value, use_bin_type=True)


def valid_payloads() -> dict[str, list[bytes]]:
    """Real messages of every kind, from the real encoders: the bases the wrong maps are made from."""
    out: dict[str, list[bytes]] = {}
    for scenario in (SCENARIO, SCENARIO_3D):
        world = setup(scenario)
        readings = observation(world, initial(scenario, world)).readings
        picks = [0, 1, int(np.flatnonzero(readings.leaders)[0]) if readings.leaders.any() else 2]
        out.setdefault("reading", []).extend(encode_readings(3, readings)[i] for i in picks)
        out.setdefault("command", []).append(encode_command(3, np.full(scenario.dim, 0.25), "a1"))
        out.setdefault("state", []).append(
            State(3, np.zeros((scenario.robots, scenario.dim)), 0, np.array([1, 2]), 4, 1).encode()
        )
    out["status"] = [Status("running", 3, TICKS, N, 0, {"wrong-tick": 2}, "", 1.5, {"sensing": 0.1}).encode()]
    out["info"] = [info_of(SCENARIO).encode()]
    out["stats"] = [AgentStats("a1", ["r000", "r001"], 10, 9, {"schema": 1}).encode()]
    out["target"] = [Target(np.array([40.0, -3.0]), "m1 viewer").encode()]
    out["retarget"] = [TargetChange(3, np.array([40.0, -3.0]), False, "out of the arena", "m1").encode()]
    return out


def info_of(scenario, run: str = RUN, ticks: int = TICKS) -> RunInfo:
    return RunInfo(
        run, scenario.robots, scenario.dim, ticks, scenario.seed, scenario.params.to_dict(), scenario.to_dict()
    )


VALID = valid_payloads()


def wrong_value(value):
    """A value of the same type as `value` but wrong (or of another type altogether)."""
    if isinstance(value, bool):
        return st.one_of(INTS, JUNK)
    if isinstance(value, int):
        return st.one_of(st.sampled_from([-1, -2, -(2**63), 2**63, 2**64 - 1]), st.booleans(), INTS, FLOATS)
    if isinstance(value, float):
        return st.one_of(FLOATS, st.booleans(), INTS)
    if isinstance(value, bytes):  # float64 arrays: NaN, inf, odd lengths, other row counts, far too many rows
        big = st.integers(1, 5).map(lambda k: f8(np.ones(k * 10_000)))
        negative = st.sampled_from([-1, -(2**40), 2**62]).map(lambda i: np.array([i], "<i8").tobytes())
        return st.one_of(FLOAT_BYTES, big, negative, st.just(value + value), st.just(value[:-1]), st.just(value[:8]))
    if isinstance(value, str):
        return st.one_of(st.text(max_size=10), st.just(""), st.just("x" * 70), st.just(value.upper()))
    if isinstance(value, dict):
        return st.dictionaries(st.text(max_size=6), st.one_of(st.sampled_from([-1, 2**63]), JUNK), min_size=1)
    if isinstance(value, list):
        return st.lists(JUNK, max_size=4)
    return JUNK


@st.composite
def wrong_maps(draw, kinds=None):
    """A real message of a kind in `kinds` (all if None) with a few fields dropped, retyped or
    given wrong values, extra fields, or the whole map nested as junk."""
    kind = draw(st.sampled_from(sorted(kinds or VALID)))
    data = msgpack.unpackb(draw(st.sampled_from(VALID[kind])), raw=False)
    names = draw(st.lists(st.sampled_from([*sorted(data), "extra"]), min_size=1, max_size=3, unique=True))
    for name in names if draw(st.integers(0, 2)) else names[:1]:  # mostly one field wrong, well typed
        how = draw(st.integers(0, 5))
        if how == 0:
            data.pop(name, None)
        elif how == 1:
            data[name] = draw(JUNK)
        else:
            data[name] = draw(wrong_value(data.get(name)))
    if draw(st.integers(0, 15)) == 0:
        data = [data] if draw(st.booleans()) else {"nested": data}
    return packed(data)


@st.composite
def mangled(draw):
    """A real message's bytes cut short, with bytes appended, or with one byte flipped."""
    raw = bytearray(draw(st.sampled_from([p for ps in VALID.values() for p in ps])))
    how = draw(st.integers(0, 2))
    if how == 0:
        return bytes(raw[: draw(st.integers(0, len(raw) - 1))])
    if how == 1:
        return bytes(raw) + draw(st.binary(min_size=1, max_size=8))
    raw[draw(st.integers(0, len(raw) - 1))] ^= draw(st.integers(1, 255))
    return bytes(raw)


def payloads(kinds=None):
    """Any bytes, mostly a message of one of `kinds` with something wrong."""
    return st.one_of(
        wrong_maps(kinds),
        wrong_maps(kinds),
        wrong_maps(kinds),
        st.binary(max_size=200),
        JUNK.map(packed),
        wrong_maps(),
        mangled(),
        st.sampled_from([p for k, ps in VALID.items() if kinds is None or k in kinds for p in ps]),
    )


RIDS = st.one_of(
    st.integers(0, N - 1).map(lambda i: keys.rid(i, N)),
    st.sampled_from(["r999", "r32", "r7", "r0007", "r-1", "r", "x007", "", "r" + "1" * 5000, "r" + "0" * 30 + "1"]),
    st.text(max_size=8),
)
KINDS_OF_KEY = ["reading", "command", "claim", "state", "status", "info", "stats", "alive", "target", "other"]


@st.composite
def any_key(draw, run: str = RUN):
    """A key of the run of any kind (robots in and out of range, ids not in their own form), of
    another run, or no key of the contract at all."""
    which = draw(st.integers(0, 9))
    if which == 9:
        return draw(st.text(max_size=40))
    where = run if which < 7 else draw(st.sampled_from(["other", "", "fuzz2", "*"]))
    rid = draw(RIDS)
    kind = draw(st.sampled_from(KINDS_OF_KEY))
    return {
        "reading": f"tether/{where}/robot/{keys.group(rid)}/{rid}/reading",
        "command": f"tether/{where}/robot/{keys.group(rid)}/{rid}/command",
        "claim": f"tether/{where}/robot/{keys.group(rid)}/{rid}/claim/{draw(st.sampled_from(['a1', 'a0', 'z9', '']))}",
        "state": f"tether/{where}/world/state",
        "status": f"tether/{where}/world/status",
        "info": f"tether/{where}/world/info",
        "stats": f"tether/{where}/agent/{draw(st.sampled_from(['a1', 'x']))}/stats",
        "alive": draw(st.sampled_from([f"tether/{where}/world/alive", f"tether/{where}/monitor/m/alive"])),
        "target": draw(st.sampled_from([f"tether/{where}/world/target", f"tether/{where}/monitor/m/target"])),
        "other": f"tether/{where}/{draw(st.text(max_size=10))}",
    }[kind]


def reasons(errors) -> list[str]:
    return [e.reason for e in errors]


def check_error(exc) -> str:
    assert isinstance(exc, WireError) and exc.reason in REASONS, exc
    return exc.reason


# ------------------------------------------------------------------ the per-robot decoders


def check_readings(decoded, count: int, dim: int) -> None:
    assert sorted([*decoded.index, *decoded.errors]) == list(range(count))
    for exc in decoded.errors.values():
        check_error(exc)
    r = decoded.readings
    assert isinstance(r, Readings) and r.dim == dim and len(r) == len(decoded.index) == len(decoded.ticks)
    assert np.isfinite(r.ranges).all() and np.isfinite(r.bearings).all() and np.isfinite(r.goals).all()
    assert (r.ranges >= 0).all() and all(type(t) is int and 0 <= t <= INT_MAX for t in decoded.ticks)
    assert not r.goals[~r.leaders].any()


def check_commands(decoded, count: int, dim: int) -> None:
    assert sorted([*decoded.index, *decoded.errors]) == list(range(count))
    for exc in decoded.errors.values():
        check_error(exc)
    assert decoded.steps.shape == (len(decoded.index), dim) and np.isfinite(decoded.steps).all()
    assert all(type(t) is int and 0 <= t <= INT_MAX for t in decoded.ticks)
    assert all(isinstance(a, str) for a in decoded.agents)


@settings(FUZZ, max_examples=100)
@given(st.lists(payloads({"reading"}), max_size=6), st.sampled_from([2, 3]))
def test_readings_decode_or_are_rejected_each_on_its_own(batch, dim):
    decoded = judged("decode/readings", lambda: decode_readings(batch, dim))
    judged("decode/readings", lambda: check_readings(decoded, len(batch), dim))
    for k, payload in enumerate(batch):  # each alone: the same verdict as in the batch
        alone = decode_readings([payload], dim)
        assert (k in decoded.errors) == (0 in alone.errors)
        if k in decoded.errors:
            assert decoded.errors[k].reason == alone.errors[0].reason
    tally("decode/readings", reasons(decoded.errors.values()), tried=len(batch))


@settings(FUZZ, max_examples=100)
@given(st.lists(payloads({"command"}), max_size=6), st.sampled_from([2, 3]))
def test_commands_decode_or_are_rejected_each_on_its_own(batch, dim):
    decoded = judged("decode/commands", lambda: decode_commands(batch, dim))
    judged("decode/commands", lambda: check_commands(decoded, len(batch), dim))
    tally("decode/commands", reasons(decoded.errors.values()), tried=len(batch))


# ------------------------------------------------------------------ the other messages


def check_message(message) -> None:
    """What a decoded message must be: finite where it must, integers int64, counts >= 0."""
    ints = {"State": ("tick", "held_steps", "rejected"), "Status": ("tick", "ticks", "live", "held_steps")}
    for name in ints.get(type(message).__name__, ()):
        value = getattr(message, name)
        assert type(value) is int and 0 <= value <= INT_MAX, (name, value)
    if isinstance(message, State):
        assert message.positions.ndim == 2 and message.positions.shape[1] in (2, 3)
        assert np.isfinite(message.positions).all() and message.leader >= -1 and (message.held >= 0).all()
    if isinstance(message, Status):
        assert math.isfinite(message.seconds) and message.phase in ("waiting", "running", "done", "aborted")
    if isinstance(message, (Status, AgentStats)):
        assert all(isinstance(k, str) and type(v) is int and 0 <= v <= INT_MAX for k, v in message.rejected.items())
    if isinstance(message, AgentStats):
        assert type(message.readings) is int and type(message.commands) is int
        assert 0 <= message.readings <= INT_MAX and 0 <= message.commands <= INT_MAX
    if isinstance(message, RunInfo):
        assert 1 <= message.robots <= MAX_ROBOTS and message.dim in (2, 3) and 0 <= message.ticks <= INT_MAX
        Params.from_dict(message.params)  # usable as the steering parameters


DECODERS = {"state": State, "status": Status, "info": RunInfo, "stats": AgentStats}
DECODERS.update(target=Target, retarget=TargetChange)  # the live view's (the world's, the monitor's)


@pytest.mark.parametrize("kind", sorted(DECODERS))
@settings(FUZZ, max_examples=80)
@given(data=st.data())
def test_every_other_message_decodes_or_is_a_typed_rejection(kind, data):
    payload = data.draw(payloads({kind}))
    cls = f"decode/{kind}"

    def decode():
        try:
            return DECODERS[kind].decode(payload)
        except WireError as exc:
            return exc

    message = judged(cls, decode)
    if isinstance(message, WireError):
        tally(cls, [check_error(message)])
    else:
        judged(cls, lambda: check_message(message))
        tally(cls)


def test_the_wire_s_robot_limit_is_the_scenarios():
    assert messages.MAX_ROBOTS == MAX_ROBOTS


@pytest.mark.parametrize(
    "field, value",
    [("tick", 2**63), ("tick", 2**64 - 1), ("tick", True), ("tick", -1), ("v", True), ("v", 1.0), ("dim", 2.0)],
)
def test_integers_are_int64_and_never_bools(field, value):
    for payload, decode in (
        (VALID["command"][0], lambda p: decode_commands([p], 2).errors[0]),
        (VALID["reading"][0], lambda p: decode_readings([p], 2).errors[0]),
    ):
        data = msgpack.unpackb(payload)
        data[field] = value
        exc = decode(packed(data))
        assert exc.reason == (Rejection.VERSION if field == "v" else Rejection.SCHEMA)
    status = msgpack.unpackb(VALID["status"][0])
    if field in status:
        status[field] = value
        with pytest.raises(WireError):
            Status.decode(packed(status))


# ------------------------------------------------------------------ the claims


@FUZZ
@given(st.lists(st.tuples(st.one_of(any_key(), st.text(max_size=30)), st.booleans()), max_size=20))
def test_claims_of_any_key_never_raise_and_the_smallest_claimant_owns(samples):
    claims = Claims(RUN, 8)
    truth: dict[int, set[str]] = {}
    for key, alive in samples:
        parsed = judged("claims", lambda key=key: keys.parse(key))
        robot = judged("claims", lambda key=key, alive=alive: claims.update(key, alive))
        if robot is None:
            continue
        assert parsed is not None and parsed.kind == keys.Kind.CLAIM and parsed.run == RUN
        assert 0 <= robot < 8 and parsed.rid == keys.rid(robot, 8)
        (truth.setdefault(robot, set()).add if alive else truth.setdefault(robot, set()).discard)(parsed.name)
    assert claims.owners == {robot: min(names) for robot, names in truth.items() if names}
    tally("claims", tried=len(samples))


# ------------------------------------------------------------------ the agent's handler

AGENT_RIDS = [keys.rid(i, N) for i in range(4)]


@FUZZ
@given(
    st.lists(
        st.lists(st.tuples(st.one_of(st.sampled_from(AGENT_RIDS), RIDS), payloads({"reading"})), max_size=5), max_size=4
    )
)
def test_the_controller_never_raises_and_answers_only_well_formed_commands(batches):
    controller = Controller(SCENARIO.params, "a1", 2)
    for rid in AGENT_RIDS:
        controller.add(rid)
    for items in batches:
        results = judged("agent/controller", lambda items=items: controller.handle(items))
        assert len(results) == len(items)
        rejected = []
        for (rid, _), result in zip(items, results):
            if isinstance(result, WireError):
                rejected.append(check_error(result))
                continue
            command = decode_commands([result], 2)  # the agent never sends what the world would reject
            assert not command.errors and command.agents == ["a1"] and rid in AGENT_RIDS, command.errors
        tally("agent/controller", rejected, tried=len(items))


def test_a_forged_reading_of_a_far_tick_does_not_mute_the_robot():
    world = setup(SCENARIO)
    state = initial(SCENARIO, world)
    controller = Controller(SCENARIO.params, "a1", 2)
    controller.add(AGENT_RIDS[0])
    for tick in range(4):
        reading = encode_readings(tick, observation(world, state).readings)[0]
        forged = encode_readings(tick + 50, observation(world, state).readings)[1]
        results = controller.handle([(AGENT_RIDS[0], reading), (AGENT_RIDS[0], forged)])
        assert isinstance(results[0], bytes) and results[1].reason == Rejection.WRONG_TICK
        steps = law.steer(SCENARIO.params, observation(world, state).readings).steps
        state = transition(world, state, steps)


# ------------------------------------------------------------------ the world's handler


def claims_of(robots: int = 8) -> Claims:
    claims = Claims(RUN, robots)
    for i in range(robots - 1):  # the last robot has no claimant
        claims.update(keys.claim(RUN, keys.rid(i, robots), "a1"), True)
        claims.update(keys.claim(RUN, keys.rid(i, robots), "b2"), True)  # a rival the rule overrules
    return claims


@st.composite
def commands_for_the_world(draw, robots: int = 8, tick: int = 5):
    """Commands that may be accepted (the owner's, this tick) or rejected for any reason."""
    rid = draw(st.one_of(st.integers(0, robots - 1).map(lambda i: keys.rid(i, robots)), RIDS))
    key = draw(st.one_of(st.just(keys.command(RUN, rid)), any_key()))
    good = encode_command(
        draw(st.sampled_from([tick, tick, tick - 1, tick + 1, 0, INT_MAX])),
        np.array(draw(st.lists(st.floats(-1, 1), min_size=2, max_size=2))),
        draw(st.sampled_from(["a1", "a1", "b2", "z", ""])),
    )
    return key, draw(st.one_of(st.just(good), payloads({"command"})))


@FUZZ
@given(st.lists(st.lists(commands_for_the_world(), max_size=8), max_size=3))
def test_the_collector_never_raises_and_rejects_all_but_the_owner_s_first_command(bursts):
    claims = claims_of()
    routes = {keys.command(RUN, keys.rid(i, 8)): i for i in range(8)}
    collector = Collector(RUN, 5, 2, claims, routes)
    for samples in bursts:
        before = int(collector.answered.sum())
        rejected = judged("world/collector", lambda samples=samples: collector.offer(samples))
        for exc in rejected:
            check_error(exc)
        assert len(rejected) + int(collector.answered.sum()) - before == len(samples)
        tally("world/collector", reasons(rejected), tried=len(samples))
    assert np.isfinite(collector.steps).all() and not collector.steps[~collector.answered].any()
    assert not collector.answered[7]  # no claimant: nobody's command is taken
    assert set(collector.held().tolist()) | set(np.flatnonzero(collector.answered).tolist()) == set(range(8))


# ------------------------------------------------------------------ the monitor's handler


def clean_traffic(scenario=SCENARIO, ticks: int = TICKS, run: str = RUN, agent: str = "a1"):
    """A whole clean run's samples, in the order the monitor takes them in (see tests/monitor/traffic.py)."""
    world = setup(scenario)
    state = initial(scenario, world)
    rids = [keys.rid(i, scenario.robots) for i in range(scenario.robots)]
    out = [(keys.status(run), Status("running", 0, ticks, scenario.robots).encode())]
    while True:
        out.append((keys.state(run), State(state.tick, state.positions, world.leader).encode()))
        if state.tick >= ticks:
            break
        readings = observation(world, state).readings
        steps = law.steer(world.params, readings).steps
        for i, payload in enumerate(encode_readings(state.tick, readings)):
            out.append((keys.reading(run, rids[i]), payload))
            out.append((keys.command(run, rids[i]), encode_command(state.tick, steps[i], agent)))
        state = transition(world, state, steps)
    out.append((keys.status(run), Status("done", state.tick, ticks, scenario.robots, 0, {}, "", 1.0).encode()))
    out.append((keys.agent_stats(run, agent), AgentStats(agent, rids, 0, 0, {}).encode()))
    return out


CLEAN = clean_traffic()
CLAIMS = [(keys.claim(RUN, keys.rid(i, N), "a1"), True) for i in range(N)]
RESULT = ("links_initial", "links_final", "link_breaks", "disconnected_ticks", "states_recorded", "first_tick")
RESULT += ("audited", "violations", "unaudited", "held_steps", "phase", "ticks", "agents", "leader_path")


def run_monitor(samples, claims=CLAIMS):
    monitor = Monitor(info_of(SCENARIO), clock=lambda: 7)
    entries = monitor.on_claims(claims)
    for k in range(0, len(samples), 37):
        entries += monitor.on_samples(samples[k : k + 37])
    entries += monitor.close()
    return monitor, entries, monitor.summary("x.mcap")


CLEAN_RESULT = {k: run_monitor(CLEAN)[2][k] for k in RESULT}


def recordable(entries) -> None:
    """Every entry goes onto its channel (protobuf) without an error, as the recorder writes it."""
    channels = Channels(Scene(SCENARIO.params.d_max, [keys.rid(i, N) for i in range(N)], False), [])
    for entry in entries:
        channels.encode(entry)


@st.composite
def forgeries(draw):
    """(key, payload) of the run that the monitor must reject whenever it comes: junk on any key of
    the run, and well-formed messages no world or owner sends (far and past ticks, a rival's
    commands, wrong shapes, stats on another agent's key, states and statuses of no tick)."""
    which = draw(st.integers(0, 6))
    rid = keys.rid(draw(st.integers(0, N - 1)), N)
    readings = observation(setup(SCENARIO), initial(SCENARIO, setup(SCENARIO))).readings
    far = draw(st.sampled_from([TICKS, TICKS + 1, INT_MAX, 10**9]))
    if which == 0:  # junk that never decodes, on any key of the run but a target's
        key = draw(any_key().filter(lambda k: k.startswith(f"tether/{RUN}/") and not k.endswith("/target")))
        return key, b"\xc1" + draw(st.binary(max_size=30))
    if which == 1:  # a reading of no tick of the run
        return keys.reading(RUN, rid), encode_readings(far, readings)[0]
    if which == 2:  # a rival's command for the robot, or anyone's for no tick of the run
        tick = draw(st.integers(0, TICKS - 1))
        return keys.command(RUN, rid), encode_command(tick, np.ones(2) * 9, draw(st.sampled_from(["b2", "a0x"])))
    if which == 3:
        return keys.command(RUN, rid), encode_command(far, np.ones(2), "a1")
    if which == 4:  # states of no tick of the run, of the wrong shape, with a leader or held robot out of range
        defect = draw(st.integers(0, 3))
        tick = draw(st.sampled_from([TICKS + 1, 10**6, INT_MAX])) if defect == 0 else draw(st.integers(0, TICKS))
        positions = np.zeros((N + draw(st.sampled_from([1, -1])), 2) if defect == 1 else (N, 2))
        leader = draw(st.sampled_from([N, 2**40])) if defect == 2 else 0
        held = np.array([draw(st.sampled_from([N, 2**40]))] if defect == 3 else [], dtype=np.int64)
        return keys.state(RUN), State(tick, positions, leader, held).encode()
    if which == 5:  # statuses of another run's length or of no tick
        status = draw(
            st.sampled_from(
                [
                    Status("done", TICKS, TICKS + 1, N),
                    Status("aborted", TICKS + 1, TICKS, N),
                    Status("running", 0, TICKS, N + 1),
                    Status("running", 0, TICKS, 2**40),
                ]
            )
        )
        return keys.status(RUN), status.encode()
    if which == 6:  # stats on another agent's key, or with junk counts
        stats = msgpack.unpackb(VALID["stats"][0])
        stats["rejected"] = draw(st.sampled_from([{"x": "junk"}, {"x": -1}, {"x": 2**64 - 1}, {"x": [1]}]))
        return keys.agent_stats(RUN, draw(st.sampled_from(["a1", "b2"]))), packed(stats)
    raise AssertionError(which)


@st.composite
def matched(draw):
    """A key of the run and a payload made for its kind (so that it gets past the key)."""
    kind = draw(st.sampled_from(["reading", "command", "state", "status", "stats"]))
    rid = keys.rid(draw(st.integers(0, N - 1)), N)
    key = {"reading": keys.reading(RUN, rid), "command": keys.command(RUN, rid), "state": keys.state(RUN)}.get(kind)
    key = key or {"status": keys.status(RUN), "stats": keys.agent_stats(RUN, "a1")}[kind]
    return key, draw(payloads({kind}))


CLAIM_KEYS = st.builds(
    lambda run, rid, agent: f"tether/{run}/robot/{keys.group(rid)}/{rid}/claim/{agent}",
    st.sampled_from([RUN, RUN, "other"]),
    RIDS,
    st.sampled_from(["a1", "a0", "z9", ""]),
)


@FUZZ
@given(
    st.lists(
        st.one_of(st.tuples(st.one_of(any_key(), any_key("other")), payloads()), matched(), forgeries()), max_size=12
    ),
    st.lists(st.tuples(st.one_of(CLAIM_KEYS, any_key()), st.booleans()), max_size=6),
    st.data(),
)
def test_the_monitor_never_raises_on_any_key_or_payload(samples, junk_claims, data):
    """Arbitrary samples on keys under the run and outside it, mixed into a clean run's traffic,
    and arbitrary liveliness samples: nothing raises, every entry is recordable, the summary is
    written, and every rejection has a reason."""
    stream = list(CLEAN)
    for sample in samples:
        stream.insert(data.draw(st.integers(0, len(stream))), sample)
    claims = CLAIMS + junk_claims

    def run():
        monitor, entries, summary = run_monitor(stream, claims)
        recordable(entries)
        json.dumps(summary)
        return monitor

    monitor = judged("monitor/handler", run)
    assert set(monitor.rejections.counts) <= REASONS
    tally("monitor/handler", monitor.rejections.counts.elements(), tried=len(samples))


@FUZZ
@given(st.lists(forgeries(), min_size=1, max_size=10), st.data())
def test_the_monitor_rejects_every_forgery_and_ends_as_the_clean_run(forged, data):
    stream = list(CLEAN)
    for sample in forged:
        stream.insert(data.draw(st.integers(1, len(stream))), sample)  # after the first status
    monitor, entries, summary = judged("monitor/forgeries", lambda: run_monitor(stream))
    recordable(entries)
    assert monitor.rejections.total == len(forged), (monitor.rejections.counts, forged)
    assert {k: summary[k] for k in RESULT} == CLEAN_RESULT
    tally("monitor/forgeries", monitor.rejections.counts.elements(), tried=len(forged))


# ------------------------------------------------------------------ oversize


def test_oversize_payloads_are_each_judged():
    """2 MB of garbage, of nils, of nested arrays, a bin field, and a reading of 10^5 rows, to
    every decoder and every handler: each is judged, none raises (the reading of 10^5 rows is more
    than a run of 32 robots has, so the monitor rejects it)."""
    size, rows = 2_000_000, 100_000
    big = [
        b"\xc1" + bytes(size),
        b"\xdd" + size.to_bytes(4, "big") + b"\xc0" * size,
        b"\x91" * size,
        packed({"v": 1, "kind": "command", "tick": 1, "dim": 2, "step": f8([0, 0]), "agent": "a", "pad": bytes(size)}),
        packed(
            {"v": 1, "kind": "reading", "tick": 1, "dim": 2, "ranges": f8(np.ones(rows)), "bearings": f8(np.ones(rows))}
        ),
    ]
    for payload in big:
        decode_readings([payload], 2), decode_commands([payload], 2)
        for cls in DECODERS.values():
            try:
                cls.decode(payload)
            except WireError as exc:
                check_error(exc)
    rid = keys.rid(0, N)
    controller = Controller(SCENARIO.params, "a1", 2)
    controller.add(rid)
    controller.handle([(rid, p) for p in big])
    Collector(RUN, 1, 2, claims_of(), {}).offer([(keys.command(RUN, rid), p) for p in big])
    monitor = Monitor(info_of(SCENARIO))
    monitor.on_claims(CLAIMS)
    for key in (keys.reading(RUN, rid), keys.command(RUN, rid), keys.state(RUN), keys.status(RUN)):
        monitor.on_samples([(key, p) for p in big])
    assert monitor.rejections.total == 4 * len(big), monitor.rejections.counts
    tally("oversize", monitor.rejections.counts.elements(), tried=len(big) * (len(DECODERS) + 2 + 1 + 1 + 4))


# ------------------------------------------------------------------ the bugs the fuzzing found


def with_fields(kind: str, **fields) -> bytes:
    return packed({**msgpack.unpackb(VALID[kind][0]), **fields})


@pytest.mark.parametrize(
    "decoder, payload",
    [
        (State, with_fields("state", held_steps=-1)),
        (State, with_fields("state", rejected=2**63)),
        (State, with_fields("state", leader=-2)),
        (State, with_fields("state", held=np.array([-1], "<i8").tobytes())),
        (Status, with_fields("status", tick=-1)),
        (Status, with_fields("status", live=True)),
        (Status, with_fields("status", rejected={"schema": "many"})),
        (Status, with_fields("status", rejected={"schema": -3})),
        (Status, with_fields("status", seconds=True)),
        (AgentStats, with_fields("stats", readings=-1)),
        (AgentStats, with_fields("stats", rejected={"x": [1]})),
        (RunInfo, with_fields("info", robots=0)),
        (RunInfo, with_fields("info", robots=2**40)),
        (RunInfo, with_fields("info", ticks=-1)),
        (RunInfo, with_fields("info", params={"d_max": "far"})),
        (RunInfo, with_fields("info", params={"gain": -1.0})),
        (RunInfo, with_fields("info", v=True)),
    ],
)
def test_wrong_values_of_the_right_type_are_rejected(decoder, payload):
    """Counts the monitor adds up, robots it lists and parameters agents steer with are checked
    where they are decoded (a negative count or a string one crashed the monitor's summary)."""
    with pytest.raises(WireError) as err:
        decoder.decode(payload)
    assert err.value.reason in (Rejection.SCHEMA, Rejection.VERSION)
    tally("regressions", [err.value.reason])


def test_keys_that_name_no_robot_of_the_run():
    """A robot id of 5,000 digits made `keys.parse` raise (int() refuses it); 'r7' and 'r0007' are
    not robot 7's key (r007): the world took commands on them that the monitor rejected."""
    long = "r" + "1" * 5000
    assert keys.parse(keys.command(RUN, long)).robot is None
    claims = Claims(RUN, 32)
    for rid in (long, "r7", "r0007", "r032"):
        assert claims.update(keys.claim(RUN, rid, "a0"), True) is None
        sample = (keys.command(RUN, rid), encode_command(0, np.zeros(2), "a0"))
        assert reasons(Collector(RUN, 0, 2, claims).offer([sample])) == [Rejection.UNKNOWN_ROBOT]
    tally("regressions", [Rejection.UNKNOWN_ROBOT] * 4, tried=5)


def test_the_monitor_rejects_what_crashed_it_or_slipped_past_it():
    """A claim on robot r999 and a state holding robot N or led by robot N raised IndexError; a
    status of 2**40 live robots could not be recorded (uint32); stats on another agent's key, puts
    on claim and info keys, and a reading of another tick went unchecked."""
    monitor = Monitor(info_of(SCENARIO), clock=lambda: 7)
    entries = monitor.on_claims([(keys.claim(RUN, "r999", "a0"), True), *CLAIMS])
    entries += monitor.on_samples(CLEAN[:3])  # the status, the state of tick 0, the first reading
    bad = [
        (keys.state(RUN), State(1, np.zeros((N, 2)), 0, np.array([N])).encode()),
        (keys.state(RUN), State(1, np.zeros((N, 2)), N).encode()),
        (keys.status(RUN), Status("running", 0, TICKS, 2**40).encode()),
        (keys.agent_stats(RUN, "b2"), AgentStats("a1", [], 0, 0, {}).encode()),
        (keys.claim(RUN, "r000", "a1"), b""),
        (keys.info(RUN), info_of(SCENARIO).encode()),
        (keys.reading(RUN, "r001"), CLEAN[2][1].replace(b"\xa4tick\x00", b"\xa4tick\x01")),
        (keys.command(RUN, "r001"), encode_command(0, np.ones(2), "b2")),
    ]
    entries += monitor.on_samples(bad)
    recordable(entries)
    assert monitor.rejections.total == len(bad) and monitor.steering.owners == {i: "a1" for i in range(N)}
    assert monitor.latest.last_tick == 0 and not monitor.outcome.agents and monitor.steering.claimants == {"a1"}
    tally("regressions", monitor.rejections.counts.elements(), tried=len(bad) + 1)
