"""The messages of a run, each beside its codec. Arrays travel as little-endian float64 bytes."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field as dc_field

import numpy as np

from tether.errors import WireError
from tether.wire.codec import Rejection, array, field, number, pack, to_bytes, unpack


_STEPS = {2: struct.Struct("<2d"), 3: struct.Struct("<3d")}


def _dim(data: dict) -> int:
    dim = field(data, "dim", int)
    if dim not in (2, 3):
        raise WireError(Rejection.SCHEMA, f"dim must be 2 or 3, got {dim}")
    return dim


def _tick(data: dict) -> int:
    tick = field(data, "tick", int)
    if tick < 0:
        raise WireError(Rejection.SCHEMA, f"tick must be >= 0, got {tick}")
    return tick


@dataclass(frozen=True, eq=False)
class Reading:
    """What robot i's sensor returns at `tick`, in its own body frame, in shuffled order and
    with no identities: ranges r̂ (M,), bearings (M, dim-1) (2D: θ; 3D: azimuth φ, zenith θ),
    and, for the leader alone, the unit goal direction ĝ (dim,)."""

    tick: int
    dim: int
    ranges: np.ndarray
    bearings: np.ndarray
    goal: np.ndarray | None = None

    def encode(self) -> bytes:
        body = {"tick": self.tick, "dim": self.dim, "ranges": to_bytes(self.ranges),
                "bearings": to_bytes(self.bearings)}
        if self.goal is not None:
            body["goal"] = to_bytes(self.goal)
        return pack("reading", body)

    @classmethod
    def decode(cls, payload: bytes) -> "Reading":
        data = unpack(payload, "reading")
        dim = _dim(data)
        ranges = array(data, "ranges", 1)[:, 0]
        bearings = array(data, "bearings", dim - 1, rows=ranges.shape[0])
        goal = array(data, "goal", dim, rows=1)[0] if data.get("goal") is not None else None
        if (ranges < 0).any():
            raise WireError(Rejection.SCHEMA, "negative range")
        return cls(_tick(data), dim, ranges, bearings, goal)


@dataclass(frozen=True, eq=False)
class Command:
    """A controller's answer to the reading of `tick`: its displacement in body frame."""

    tick: int
    step: np.ndarray
    agent: str

    def encode(self) -> bytes:
        return pack("command", {"tick": self.tick, "dim": int(self.step.shape[0]),
                                "step": to_bytes(self.step), "agent": self.agent})

    @classmethod
    def decode(cls, payload: bytes) -> "Command":
        data = unpack(payload, "command")
        dim = _dim(data)
        tick, raw = _tick(data), data.get("step")
        if type(raw) is bytes and len(raw) == 8 * dim:  # the common case, without numpy's per-call cost
            values = _STEPS[dim].unpack(raw)
            if all(map(math.isfinite, values)):
                return cls(tick, np.array(values), field(data, "agent", str))
        return cls(tick, array(data, "step", dim, rows=1)[0], field(data, "agent", str))


@dataclass(frozen=True, eq=False)
class State:
    """True state before the step of `tick`, for the monitor: positions (N, dim) in robot order,
    the leader's index (-1: none), the robots held still in the step that led here, and the
    world's running totals."""

    tick: int
    positions: np.ndarray
    leader: int
    held: np.ndarray = dc_field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    held_steps: int = 0
    rejected: int = 0

    def encode(self) -> bytes:
        return pack("state", {"tick": self.tick, "dim": int(self.positions.shape[1]),
                              "positions": to_bytes(self.positions), "leader": self.leader,
                              "held": np.ascontiguousarray(self.held, "<i8").tobytes(),
                              "held_steps": self.held_steps, "rejected": self.rejected})

    @classmethod
    def decode(cls, payload: bytes) -> "State":
        data = unpack(payload, "state")
        dim = _dim(data)
        held = field(data, "held", bytes)
        if len(held) % 8:
            raise WireError(Rejection.SCHEMA, "field 'held' is not int64 bytes")
        return cls(_tick(data), array(data, "positions", dim), field(data, "leader", int),
                   np.frombuffer(held, "<i8"), field(data, "held_steps", int), field(data, "rejected", int))


PHASES = ("waiting", "running", "done", "aborted")


def profile(data: dict) -> dict:
    """Optional map of named measurements (seconds spent per stage, peak RSS in MB)."""
    value = data.get("profile", {})
    if not isinstance(value, dict) or not all(isinstance(k, str) and isinstance(v, (int, float))
                                              and not isinstance(v, bool) for k, v in value.items()):
        raise WireError(Rejection.SCHEMA, "field 'profile' must map names to numbers")
    return value


@dataclass(frozen=True)
class Status:
    """The world's phase; `done` and `aborted` end the run for agents and monitor."""

    phase: str
    tick: int
    ticks: int
    live: int = 0
    held_steps: int = 0
    rejected: dict = dc_field(default_factory=dict)
    reason: str = ""
    seconds: float = 0.0
    profile: dict = dc_field(default_factory=dict)

    def encode(self) -> bytes:
        return pack("status", {"phase": self.phase, "tick": self.tick, "ticks": self.ticks,
                               "live": self.live, "held_steps": self.held_steps,
                               "rejected": dict(self.rejected), "reason": self.reason,
                               "seconds": self.seconds, "profile": dict(self.profile)})

    @classmethod
    def decode(cls, payload: bytes) -> "Status":
        data = unpack(payload, "status")
        phase = field(data, "phase", str)
        if phase not in PHASES:
            raise WireError(Rejection.SCHEMA, f"unknown phase {phase!r}")
        return cls(phase, field(data, "tick", int), field(data, "ticks", int), field(data, "live", int),
                   field(data, "held_steps", int), field(data, "rejected", dict), field(data, "reason", str),
                   number(data, "seconds"), profile(data))


@dataclass(frozen=True)
class RunInfo:
    """The world's answer on `world/info`: what agents and monitor need to join the run."""

    run: str
    robots: int
    dim: int
    ticks: int
    seed: int
    params: dict
    scenario: dict

    def encode(self) -> bytes:
        return pack("info", {"run": self.run, "robots": self.robots, "dim": self.dim, "ticks": self.ticks,
                             "seed": self.seed, "params": self.params, "scenario": self.scenario})

    @classmethod
    def decode(cls, payload: bytes) -> "RunInfo":
        data = unpack(payload, "info")
        return cls(field(data, "run", str), field(data, "robots", int), _dim(data), field(data, "ticks", int),
                   field(data, "seed", int), field(data, "params", dict), field(data, "scenario", dict))


@dataclass(frozen=True)
class AgentStats:
    """An agent's totals, published when the run ends or the agent leaves."""

    agent: str
    robots: list
    readings: int
    commands: int
    rejected: dict
    profile: dict = dc_field(default_factory=dict)

    def encode(self) -> bytes:
        return pack("stats", {"agent": self.agent, "robots": list(self.robots), "readings": self.readings,
                              "commands": self.commands, "rejected": dict(self.rejected),
                              "profile": dict(self.profile)})

    @classmethod
    def decode(cls, payload: bytes) -> "AgentStats":
        data = unpack(payload, "stats")
        return cls(field(data, "agent", str), field(data, "robots", list), field(data, "readings", int),
                   field(data, "commands", int), field(data, "rejected", dict), profile(data))
