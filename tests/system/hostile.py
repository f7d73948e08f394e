"""Hostile peers for tests/system/test_hostile.py only: plain zenoh sessions that speak the wire
contract (tether.wire's encoders and keys) to attack a run.

    python hostile.py rogue CONFIG AGENT ROBOTS SCALE   # an agent that claims robots already claimed
    python hostile.py flood CONFIG                      # forged, malformed and oversize traffic

CONFIG is a JSON file: `run`, `ticks`, `gate` (the tick the run is held at while the flood comes),
`world` (its endpoint), `listen` (agent id -> endpoint), `readers` (robot id -> the agents that
subscribe to its readings), `agents` (every agent id) and `manifest` (where the flood writes what it
sent and which process must reject each message, for which reason).

A rogue waits until every robot it wants is claimed by another agent, then claims them too and
steers them with the law times SCALE. If its id sorts before their owner's, it owns them by the
smallest-id rule (the owner sees its token and releases them; it prints `owner` when they have);
it answers every tick, but holds its commands of the gate tick until the flood says `go`, so the
world waits at the gate while the flood comes. If its id sorts after, the owner keeps them (it
prints `rival`), and it commands them only at the gate tick, REPEAT times each: every one of those
commands reaches the world while it waits at the gate and is rejected (`not-claimant`).

The flood holds a monitor token (the world waits for it before tick 0), waits for the state of the
gate tick, and sends every class of bad input; it prints `flooded`, and on a line `go` on its stdin
lets the rogue answer the gate tick."""

from __future__ import annotations

import json
import logging
import math
import os
import sys
import time
from collections import Counter

import msgpack
import numpy as np
import zenoh

from tether import bus, law, options
from tether.agents.controller import Controller
from tether.errors import WireError
from tether.params import Params
from tether.readings import Readings
from tether.wire import (
    AgentStats,
    Rejection,
    Rejections,
    State,
    Status,
    claims,
    decode_commands,
    encode_batch,
    encode_command,
    keys,
)
from tether.wire.robots import encode_readings

log = logging.getLogger("hostile")
REPEAT = 3  # commands a rival sends per robot at the gate tick
FLOOD_REPEAT = 5  # well-formed forged commands per robot and tick
HOSTILE = "h-hostile"  # the flood's own agent id
INT_MAX = 2**63 - 1
PUT = zenoh.SampleKind.PUT


def gate_key(run: str) -> str:
    return f"hostile/{run}/go"  # outside tether/<run>/**: no process of the run sees it


def ended(sample, rejections: Rejections) -> bool:
    try:
        return Status.decode(sample.payload.to_bytes()).phase in ("done", "aborted")
    except WireError as exc:
        rejections.add(exc)
        return False


# ------------------------------------------------------------------ the rogue agent


def rogue(config: dict, agent: str, robots: str, scale: float) -> None:
    run, gate = config["run"], config["gate"]
    conf = bus.config("peer", [config["listen"][agent]], [config["world"]])
    with bus.open_session(conf) as session:
        info = bus.fetch_info(session, run, 60)
        rids = [keys.rid(i, info.robots) for i in options.indices(robots)]
        rivals = session.liveliness().declare_subscriber(
            keys.claims(run), zenoh.handlers.FifoChannel(1 << 16), history=True
        )
        holders: dict[str, set[str]] = {rid: set() for rid in rids}

        def others(until: float, done) -> None:
            """Track the claims until `done` holds of every robot's other claimants, or fail at `until`."""
            while True:
                for sample in bus.drain(rivals):
                    claim = claims.parse(str(sample.key_expr), run, info.known)  # (a token may claim a run of robots)
                    for robot in claim.robots if claim is not None else ():
                        rid = keys.rid(robot, info.robots)
                        if rid in holders:
                            (holders[rid].add if sample.kind == PUT else holders[rid].discard)(claim.agent)
                if done({rid: holders[rid] - {agent} for rid in rids}):
                    return
                if time.monotonic() > until:
                    raise SystemExit(f"{agent}: claims never settled: {holders}")
                time.sleep(0.01)

        others(time.monotonic() + 60, lambda theirs: all(theirs.values()))  # every robot already claimed
        owner = all(agent < min(holders[rid] - {agent}) for rid in rids)  # the smallest id owns a robot
        readings = {rid: bus.subscriber(session, keys.reading(run, rid), capacity=4096) for rid in rids}
        commands = {rid: bus.publisher(session, keys.command(run, rid)) for rid in rids}
        status = bus.subscriber(session, keys.status(run), capacity=1024)
        go = bus.subscriber(session, gate_key(run), capacity=16)
        tokens = [session.liveliness().declare_token(keys.claim(run, rid, agent)) for rid in rids]
        if owner:  # the others release what the smallest id owns
            others(time.monotonic() + 60, lambda theirs: not any(theirs.values()))
            print("owner", flush=True)
        else:
            time.sleep(1.0)
            others(time.monotonic(), lambda theirs: all(theirs.values()))  # and they keep them
            print("rival", flush=True)

        def steer(params, batch):
            return law.steer(params, batch).steps * scale

        controller = Controller(Params.from_dict(info.params), agent, info.dim, steer)
        for rid in rids:
            controller.add(rid)
        rejections, read, sent, held, opened = Rejections(log), 0, 0, [], False
        waited = None
        while True:
            items = [(rid, s.payload.to_bytes()) for rid in rids for s in bus.drain(readings[rid])]
            read += len(items)
            for (rid, _), result in zip(items, controller.handle(items)):
                if isinstance(result, WireError):
                    rejections.add(result)
                    continue
                tick = decode_commands([result], info.dim).ticks[0]
                if owner and tick == gate and not opened:
                    held.append((rid, result))
                    waited = waited or time.monotonic()
                elif owner:
                    commands[rid].put(result)
                    sent += 1
                elif tick == gate:
                    for _ in range(REPEAT):
                        commands[rid].put(result)
                        sent += 1
            if held and (bus.drain(go) or time.monotonic() - waited > 50):
                opened = True
                for rid, result in held:
                    commands[rid].put(result)
                    sent += 1
                held = []
            if any(ended(sample, rejections) for sample in bus.drain(status)):
                break
            time.sleep(1e-3)
        stats = AgentStats(agent, sorted(rids), read, sent, dict(rejections.counts))
        session.put(keys.agent_stats(run, agent), stats.encode(), congestion_control=zenoh.CongestionControl.BLOCK)
        print(json.dumps({"agent": agent, "sent": sent, "rejected": dict(rejections.counts)}), flush=True)
        time.sleep(0.3)
        for token in tokens:
            token.undeclare()


# ------------------------------------------------------------------ the flood


def f8(values) -> bytes:
    return np.asarray(values, dtype="<f8").tobytes()


def packed(data: dict) -> bytes:
    return msgpack.packb(data, use_bin_type=True)


class Manifest:
    """What the flood sent, per class: how many messages, and how many each process must reject, by reason."""

    def __init__(self):
        self.classes: dict[str, dict] = {}

    def sent(self, cls: str, world: str | None = None, monitor: str | None = None, agents: dict | None = None) -> None:
        row = self.classes.setdefault(cls, {"tried": 0, "world": Counter(), "monitor": Counter(), "agents": {}})
        row["tried"] += 1
        if world:
            row["world"][world] += 1
        if monitor:
            row["monitor"][monitor] += 1
        for agent, reason in (agents or {}).items():
            if reason:
                row["agents"].setdefault(agent, Counter())[reason] += 1

    def to_json(self) -> dict:
        return {
            cls: {
                "tried": row["tried"],
                "world": dict(row["world"]),
                "monitor": dict(row["monitor"]),
                "agents": {a: dict(c) for a, c in row["agents"].items()},
            }
            for cls, row in self.classes.items()
        }


def flood(config: dict) -> None:
    run, gate, ticks = config["run"], config["gate"], config["ticks"]
    endpoints = [config["world"], config["monitor"], *config["listen"].values()]
    with bus.open_session(bus.config("peer", [], endpoints)) as session:
        info = bus.fetch_info(session, run, 60)
        n, dim = info.robots, info.dim
        rids = [keys.rid(i, n) for i in range(n)]
        forged_on = [rids[i] for i in config["forged"]]  # robots whose readings only real agents take
        states = bus.subscriber(session, keys.state(run), capacity=1 << 16)
        status = bus.subscriber(session, keys.status(run), capacity=1024)
        token = session.liveliness().declare_token(keys.monitor(run, "hostile"))  # the world waits for it
        # (no junk answers on world/info: a get keeps one reply per key, so junk can hide the world
        # from a second world, which then serves the run too; see the report of issue 15)
        until = time.monotonic() + 120
        while not any(State.decode(s.payload.to_bytes()).tick >= gate for s in bus.drain(states)):
            if time.monotonic() > until:
                raise SystemExit("the run never reached the gate")
            time.sleep(0.01)
        time.sleep(1.0)  # every process takes in the gate tick's traffic (the world waits there)
        m = Manifest()

        def put(key: str, payload: bytes) -> None:
            session.put(key, payload, congestion_control=zenoh.CongestionControl.BLOCK)

        def reading_to(rid: str, payload: bytes, cls: str, reason: str, monitor: str | None = None) -> None:
            put(keys.reading(run, rid), payload)
            m.sent(cls, monitor=monitor or reason, agents={a: reason for a in config["readers"].get(rid, [])})

        def command_to(key: str, payload: bytes, cls: str, world: str, monitor: str | None = None) -> None:
            put(key, payload)
            m.sent(cls, world=world, monitor=monitor or world)

        junk = b"\xc1" + os.urandom(63)  # 0xc1 is no msgpack type: undecodable at once
        for rid in rids:  # -------------------------------- garbage on every key of the run
            reading_to(rid, junk, "garbage", Rejection.UNDECODABLE)
            command_to(keys.command(run, rid), junk, "garbage", Rejection.UNDECODABLE)
        for key in (keys.state(run), keys.agent_stats(run, HOSTILE)):
            put(key, junk)
            m.sent("garbage", monitor=Rejection.UNDECODABLE)
        put(keys.status(run), junk)
        m.sent("garbage", monitor=Rejection.UNDECODABLE, agents={a: Rejection.UNDECODABLE for a in config["agents"]})
        nothing_put = [keys.info(run), keys.world_alive(run), keys.claim(run, rids[0], HOSTILE), keys.monitor(run, "h")]
        for key in [*nothing_put, f"tether/{run}/junk/x"]:
            put(key, junk)
            m.sent("garbage", monitor=Rejection.UNKNOWN_KEY)

        def reading(tick=gate + 5, rows: int = 3, **change) -> bytes:
            data = {"v": 1, "kind": "reading", "tick": tick, "dim": dim, "ranges": f8(np.full(rows, 9.0))}
            data["bearings"] = f8(np.linspace(0, 1, rows * (dim - 1)))
            data.update(change)
            return packed({k: v for k, v in data.items() if v is not None})

        def command(tick=gate, agent=HOSTILE, **change) -> bytes:
            data = {"v": 1, "kind": "command", "tick": tick, "dim": dim, "step": f8(np.full(dim, 0.1)), "agent": agent}
            data.update(change)
            return packed({k: v for k, v in data.items() if v is not None})

        malformed_readings = {
            Rejection.VERSION: [reading(v=2), reading(v=True)],
            Rejection.SCHEMA: [
                reading(ranges=b"\x00" * 7),
                reading(bearings=f8([0.0])),
                reading(dim=3),
                reading(tick=-1),
                reading(tick=2**64 - 1),
                reading(tick=True),
                reading(kind="command"),
                reading(ranges=f8([9.0, -1.0, 9.0])),
                reading(bearings=None),
                reading(goal=f8([1.0])),
            ],
            Rejection.NON_FINITE: [
                reading(ranges=f8([9.0, math.nan, 9.0])),
                reading(bearings=f8(np.tile([0.0, math.inf, 0.0], dim - 1))),
                reading(goal=f8([math.nan] * dim)),
            ],
        }
        malformed_commands = {
            Rejection.VERSION: [command(v=2)],
            Rejection.SCHEMA: [
                command(step=f8([0.1] * (dim + 1))),
                command(agent=None),
                command(agent=7),
                command(dim=5),
            ],
            Rejection.NON_FINITE: [command(step=f8([math.nan] * dim)), command(step=f8([math.inf] * dim))],
        }
        for rid in forged_on:  # ------------------------ malformed, each rejected for its reason
            for reason, payloads in malformed_readings.items():
                for payload in payloads:
                    reading_to(rid, payload, f"malformed/{reason}", reason)
            for reason, payloads in malformed_commands.items():
                for payload in payloads:
                    command_to(keys.command(run, rid), payload, f"malformed/{reason}", reason)
        sensed = Readings.one(np.array([8.0, 10.5, 12.0]), np.tile([[0.3], [2.0], [-2.5]], (1, dim - 1)))
        for rid in forged_on:  # ------------------------ well-formed readings of ticks the world is not at
            for tick in (0, 1, gate - 5, gate + 5, ticks + 3, INT_MAX):
                reading_to(rid, encode_readings(tick, sensed)[0], "forged-readings", Rejection.WRONG_TICK)
        for rid in forged_on:  # ------------------------ a flood of commands of robots it does not own
            for tick in (gate, 0, gate - 1, gate + 1, gate + 40, ticks + 5, INT_MAX):
                for _ in range(FLOOD_REPEAT):
                    world = Rejection.NOT_CLAIMANT if tick == gate else Rejection.WRONG_TICK
                    monitor = Rejection.WRONG_TICK if tick >= ticks else Rejection.NOT_CLAIMANT
                    payload = encode_command(tick, np.full(dim, 2.0), HOSTILE)
                    command_to(keys.command(run, rid), payload, "command-flood", world, monitor)
        mine = keys.agent_commands(run, HOSTILE)  # ------ an agent's commands: whole, then row by row
        one = msgpack.unpackb(encode_batch(gate, np.array([8]), np.zeros((1, dim)), HOSTILE))
        for payload, reason in (
            (junk, Rejection.UNDECODABLE),
            (packed({**one, "v": 2}), Rejection.VERSION),
            (packed({**one, "agent": "someone-else"}), Rejection.SCHEMA),  # not the key's agent
            (packed({**one, "robots": one["robots"] * 2}), Rejection.SCHEMA),  # two robots, one step
        ):
            put(mine, payload)
            m.sent("agent-commands", world=reason, monitor=reason)
        robots = np.array(config["forged"] + [n, -1], dtype=np.int64)
        steps = np.full((len(robots), dim), 2.0)
        steps[0] = math.nan
        put(mine, encode_batch(gate, robots, steps, HOSTILE))
        for row in range(len(robots)):
            reason = (
                Rejection.NON_FINITE
                if row == 0
                else Rejection.UNKNOWN_ROBOT
                if robots[row] in (n, -1)
                else Rejection.NOT_CLAIMANT
            )
            m.sent("agent-commands", world=reason, monitor=reason)
        for rid in ("r999", keys.rid(n, n), "r7", "r0008", "r" + "1" * 5000):  # -- robots the run has not
            command_to(keys.command(run, rid), command(), "unknown-robots", Rejection.UNKNOWN_ROBOT)
            put(keys.reading(run, rid), reading())  # (an agent subscribed to its key group rejects it too)
            by_group = {a: Rejection.UNKNOWN_ROBOT for a in config["groups"].get(keys.group(rid), [])}
            m.sent("unknown-robots", monitor=Rejection.UNKNOWN_ROBOT, agents=by_group)
        zeros = np.zeros((n, dim))
        for payload, reason in (  # ------------------------------- states no world sends
            (State(0, zeros, 0).encode(), Rejection.WRONG_TICK),
            (State(gate + 5, zeros, 0).encode(), Rejection.WRONG_TICK),
            (State(ticks + 1, zeros, 0).encode(), Rejection.WRONG_TICK),
            (State(INT_MAX, zeros, 0).encode(), Rejection.WRONG_TICK),
            (State(gate + 1, np.full((n, dim), math.nan), 0).encode(), Rejection.NON_FINITE),
            (State(gate + 1, zeros, 0, np.array([n])).encode(), Rejection.SCHEMA),
            (State(gate + 1, zeros, 0, np.array([-1])).encode(), Rejection.SCHEMA),
            (State(gate + 1, zeros, n).encode(), Rejection.SCHEMA),
            (State(gate + 1, zeros, -7).encode(), Rejection.SCHEMA),
            (State(gate + 1, zeros[1:], 0).encode(), Rejection.SCHEMA),
            (State(gate + 1, np.zeros((n, 5 - dim)), 0).encode(), Rejection.SCHEMA),
        ):
            put(keys.state(run), payload)
            m.sent("forged-states", monitor=reason)
        everyone = config["agents"]
        good = Status("running", gate, ticks, n).encode()
        for payload, monitor, agents in (  # ----------------- statuses: none may end the run
            (Status("running", 0, ticks + 1, n).encode(), Rejection.SCHEMA, None),
            (Status("running", 0, ticks, 2**40).encode(), Rejection.SCHEMA, None),
            (packed({**msgpack.unpackb(good), "phase": "done", "tick": -1}), Rejection.SCHEMA, Rejection.SCHEMA),
            (
                packed({**msgpack.unpackb(good), "phase": "aborted", "rejected": {"x": "junk"}}),
                Rejection.SCHEMA,
                Rejection.SCHEMA,
            ),
            (
                packed({**msgpack.unpackb(good), "phase": "done", "seconds": math.nan}),
                Rejection.NON_FINITE,
                Rejection.NON_FINITE,
            ),
            (packed({**msgpack.unpackb(good), "phase": "DONE"}), Rejection.SCHEMA, Rejection.SCHEMA),
            (packed({**msgpack.unpackb(good), "phase": "done", "ticks": True}), Rejection.SCHEMA, Rejection.SCHEMA),
        ):
            put(keys.status(run), payload)
            m.sent("forged-status", monitor=monitor, agents={a: agents for a in everyone})
        for payload in (  # ------------------------------------------- stats of another agent, or junk
            AgentStats(everyone[0], [], 1, 1, {}).encode(),
            AgentStats(HOSTILE, [], -1, 1, {}).encode(),
            AgentStats(HOSTILE, [], 1, 1, {"x": -1}).encode(),
        ):
            put(keys.agent_stats(run, HOSTILE), payload)
            m.sent("forged-stats", monitor=Rejection.SCHEMA)
        big = 10_000_000  # ---------------------------------- oversize: 10 MB, and a reading of 10^6 rows
        reading_to(forged_on[0], b"\xc1" + bytes(big), "oversize", Rejection.UNDECODABLE)
        command_to(keys.command(run, forged_on[0]), b"\xc1" + bytes(big), "oversize", Rejection.UNDECODABLE)
        rows = 1_000_000
        reading_to(forged_on[1], reading(ticks + 3, rows), "oversize", Rejection.SCHEMA)  # (more rows than robots)
        command_to(keys.command(run, forged_on[2]), command(pad=bytes(big)), "oversize", Rejection.NOT_CLAIMANT)
        put(keys.state(run), State(0, np.zeros((big // (8 * dim), dim)), 0).encode())
        m.sent("oversize", monitor=Rejection.SCHEMA)
        bogus = [  # ------------------------------------------ claims on robots the run has not
            session.liveliness().declare_token(keys.claim(run, rid, HOSTILE))
            for rid in ("r999", keys.rid(n, n), "r7", "r" + "2" * 5000)
        ]
        for _ in bogus:
            m.sent("bogus-claims")
        time.sleep(1.0)
        print("flooded", flush=True)
        line = sys.stdin.readline()  # the test's `go` (the second world asks for the run meanwhile)
        with open(config["manifest"], "w") as f:
            json.dump(m.to_json(), f)
        if line.strip() == "go":
            put(gate_key(run), b"go")
        until = time.monotonic() + 120
        while not any(ended(s, Rejections(log)) for s in bus.drain(status)) and time.monotonic() < until:
            time.sleep(0.01)
        for entity in (*bogus, token):
            entity.undeclare()


def main(role: str, path: str, *args: str) -> None:
    bus.stop_on_signals()
    config = json.loads(open(path).read())
    if role == "rogue":
        agent, robots, scale = args
        rogue(config, agent, robots, float(scale))
    else:
        flood(config)


if __name__ == "__main__":
    main(*sys.argv[1:])
