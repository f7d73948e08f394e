"""The robots' records: /robots/readings and /robots/commands (one message a tick for every
robot, a robot's data found by its index), /monitor/violations (the audit's verdicts) and
/agents/stats. Schemas: tether.proto."""

from __future__ import annotations

import numpy as np

from tether.monitor.log import proto
from tether.monitor.log import records as r
from tether.monitor.log import tether_pb2 as pb
from tether.readings import Readings
from tether.wire import AgentStats

READINGS, COMMANDS, VIOLATIONS, STATS = "/robots/readings", "/robots/commands", "/monitor/violations", "/agents/stats"


def readings(t: r.TickReadings) -> bytes:
    """A tick's readings as a tether.Readings message, encoded."""
    rows = t.readings
    leaders = np.flatnonzero(rows.leaders)
    leader = int(t.robots[leaders[0]]) if len(leaders) else -1
    numbers = pb.Readings(tick=t.tick, dim=rows.dim, robots=t.robots.tolist(), offsets=rows.offsets.tolist())
    return b"".join(
        (
            numbers.SerializeToString(),  # fields 1-4; the doubles' fields from their arrays
            proto.doubles(5, rows.ranges),
            proto.doubles(6, rows.bearings),
            proto.uint(7, leader),
            proto.doubles(8, rows.goals[leaders[0]]) if len(leaders) else b"",
        )
    )


def decode_readings(m: pb.Readings) -> r.TickReadings:
    robots = np.array(m.robots, dtype=np.int64)
    goals, leaders = np.zeros((len(robots), m.dim)), robots == m.leader
    goals[leaders] = np.array(m.goal, dtype=float)
    rows = Readings(
        m.dim,
        np.array(m.offsets, dtype=np.int64),
        np.array(m.ranges, dtype=float),
        np.array(m.bearings, dtype=float),
        goals,
        leaders,
    )
    return r.TickReadings(m.tick, robots, rows)


def commands(t: r.TickCommands) -> bytes:
    """A tick's commands as a tether.Commands message, encoded (the numbers' fields from their arrays)."""
    names = sorted(set(t.agents) - {""})
    index = {a: k for k, a in enumerate(names)}
    index.setdefault("", 0)
    agent = list(map(index.__getitem__, t.agents))
    packed = (  # uint32 varints below 128 are one byte each
        proto.length(6, bytes(agent)) if len(names) < 128 else pb.Commands(agent=agent).SerializeToString()
    )
    return b"".join(
        (
            pb.Commands(tick=t.tick, dim=t.steps.shape[1]).SerializeToString(),  # fields 1-2
            proto.doubles(3, t.steps.ravel()),
            proto.length(4, np.ascontiguousarray(t.answered, dtype=np.uint8).tobytes()),
            proto.doubles(5, np.linalg.norm(t.steps, axis=1)),
            packed,
            pb.Commands(agents=names).SerializeToString(),  # field 7
        )
    )


def decode_commands(m: pb.Commands) -> r.TickCommands:
    steps = np.array(m.steps, dtype=float).reshape(-1, m.dim)
    answered = np.array(m.answered, dtype=bool)
    agents = [m.agents[k] if ok else "" for k, ok in zip(m.agent, answered)]
    return r.TickCommands(m.tick, answered, steps, agents)


def violation(v: r.Offence) -> pb.Violation:
    return pb.Violation(
        tick=v.tick, robot=v.robot, rid=v.rid, agent=v.agent, bound=v.bound, length=v.length, step=v.step.tolist()
    )


def stats(s: AgentStats) -> pb.AgentStats:
    return pb.AgentStats(
        agent=s.agent,
        robots=[str(x) for x in s.robots],
        readings=s.readings,
        commands=s.commands,
        rejected=dict(s.rejected),
    )
