"""The messages of a run besides the per-robot ones (`tether.wire.robots`), each beside its
codec. Arrays travel as little-endian float64 bytes."""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from tether.errors import WireError
from tether.wire.codec import Rejection, array, field, number, pack, to_bytes, unpack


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
        return pack(
            "state",
            {
                "tick": self.tick,
                "dim": int(self.positions.shape[1]),
                "positions": to_bytes(self.positions),
                "leader": self.leader,
                "held": np.ascontiguousarray(self.held, "<i8").tobytes(),
                "held_steps": self.held_steps,
                "rejected": self.rejected,
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> State:
        data = unpack(payload, "state")
        dim = _dim(data)
        held = field(data, "held", bytes)
        if len(held) % 8:
            raise WireError(Rejection.SCHEMA, "field 'held' is not int64 bytes")
        return cls(
            _tick(data),
            array(data, "positions", dim),
            field(data, "leader", int),
            np.frombuffer(held, "<i8"),
            field(data, "held_steps", int),
            field(data, "rejected", int),
        )


PHASES = ("waiting", "running", "done", "aborted")


def profile(data: dict) -> dict:
    """Optional map of named measurements (seconds spent per stage, peak RSS in MB)."""
    value = data.get("profile", {})
    if not isinstance(value, dict) or not all(
        isinstance(k, str) and isinstance(v, (int, float)) and not isinstance(v, bool) for k, v in value.items()
    ):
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
        return pack(
            "status",
            {
                "phase": self.phase,
                "tick": self.tick,
                "ticks": self.ticks,
                "live": self.live,
                "held_steps": self.held_steps,
                "rejected": dict(self.rejected),
                "reason": self.reason,
                "seconds": self.seconds,
                "profile": dict(self.profile),
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> Status:
        data = unpack(payload, "status")
        phase = field(data, "phase", str)
        if phase not in PHASES:
            raise WireError(Rejection.SCHEMA, f"unknown phase {phase!r}")
        return cls(
            phase,
            field(data, "tick", int),
            field(data, "ticks", int),
            field(data, "live", int),
            field(data, "held_steps", int),
            field(data, "rejected", dict),
            field(data, "reason", str),
            number(data, "seconds"),
            profile(data),
        )


@dataclass(frozen=True)
class RunInfo:
    """The world's answer on `world/info`: what agents and monitor need to join the run, and which
    world serves it (`world`: its zenoh session id)."""

    run: str
    robots: int
    dim: int
    ticks: int
    seed: int
    params: dict
    scenario: dict
    world: str = ""

    def encode(self) -> bytes:
        return pack(
            "info",
            {
                "run": self.run,
                "robots": self.robots,
                "dim": self.dim,
                "ticks": self.ticks,
                "seed": self.seed,
                "params": self.params,
                "scenario": self.scenario,
                "world": self.world,
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> RunInfo:
        data = unpack(payload, "info")
        return cls(
            field(data, "run", str),
            field(data, "robots", int),
            _dim(data),
            field(data, "ticks", int),
            field(data, "seed", int),
            field(data, "params", dict),
            field(data, "scenario", dict),
            field(data, "world", str) if "world" in data else "",
        )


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
        return pack(
            "stats",
            {
                "agent": self.agent,
                "robots": list(self.robots),
                "readings": self.readings,
                "commands": self.commands,
                "rejected": dict(self.rejected),
                "profile": dict(self.profile),
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> AgentStats:
        data = unpack(payload, "stats")
        return cls(
            field(data, "agent", str),
            field(data, "robots", list),
            field(data, "readings", int),
            field(data, "commands", int),
            field(data, "rejected", dict),
            profile(data),
        )
