"""The messages of a run besides the per-robot ones (`tether.wire.robots`), each beside its
codec. Arrays travel as little-endian float64 bytes."""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from tether.errors import TetherError, WireError
from tether.params import Params
from tether.wire.codec import Rejection, array, count, counts, field, number, pack, to_bytes, unpack

MAX_ROBOTS = 1_000_000  # tether.scenario.parse.MAX_ROBOTS (not imported: the scenario package is heavy)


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
    the leader's index (-1: none), the robots held still in the step that led here, the world's
    running totals, the leader's target location (None: it follows a heading) and its world-frame
    heading in force during `tick` (None: no leader, or a sender that does not say; a world
    resumes from it, docs/protocol.md). In an open group (§VII) `positions` has a row for every
    robot that ever was and `present` marks those in the group (None: all; on the wire, the
    optional `departed` indices)."""

    tick: int
    positions: np.ndarray
    leader: int
    held: np.ndarray = dc_field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    held_steps: int = 0
    rejected: int = 0
    target: np.ndarray | None = None
    heading: np.ndarray | None = None
    present: np.ndarray | None = None  # the robots in the group (None: all; §VII)

    def encode(self) -> bytes:
        departed = b"" if self.present is None else np.flatnonzero(~self.present).astype("<i8").tobytes()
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
                "target": b"" if self.target is None else to_bytes(self.target),
                "heading": b"" if self.heading is None else to_bytes(self.heading),
                **({"departed": departed} if departed else {}),
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> State:
        data = unpack(payload, "state")
        dim = _dim(data)
        held = field(data, "held", bytes)
        if len(held) % 8 or (np.frombuffer(held, "<i8") < 0).any():
            raise WireError(Rejection.SCHEMA, "field 'held' is not robot indices (int64 bytes)")
        leader = field(data, "leader", int)
        if leader < -1:
            raise WireError(Rejection.SCHEMA, f"field 'leader' must be >= -1, got {leader}")
        target = array(data, "target", dim) if data.get("target") else np.zeros((0, dim))
        if len(target) > 1:
            raise WireError(Rejection.SCHEMA, f"field 'target' holds {len(target)} points")
        heading = array(data, "heading", dim) if data.get("heading") else np.zeros((0, dim))  # optional
        if len(heading) > 1:
            raise WireError(Rejection.SCHEMA, f"field 'heading' holds {len(heading)} vectors")
        positions = array(data, "positions", dim)
        present = None
        if data.get("departed"):  # optional: the robots that left the group (§VII)
            gone = field(data, "departed", bytes)
            indices = np.frombuffer(gone, "<i8") if len(gone) % 8 == 0 else np.zeros(0, "<i8")
            if len(gone) % 8 or not len(indices) or indices.min() < 0 or indices.max() >= len(positions):
                raise WireError(Rejection.SCHEMA, "field 'departed' is not robot indices of this state")
            present = np.ones(len(positions), dtype=bool)
            present[indices] = False
        return cls(
            _tick(data),
            positions,
            leader,
            np.frombuffer(held, "<i8"),
            count(data, "held_steps"),
            count(data, "rejected"),
            target[0] if len(target) else None,
            heading[0] if len(heading) else None,
            present,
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
            count(data, "tick"),
            count(data, "ticks"),
            count(data, "live"),
            count(data, "held_steps"),
            counts(data, "rejected"),
            field(data, "reason", str),
            number(data, "seconds"),
            profile(data),
        )


@dataclass(frozen=True)
class RunInfo:
    """The world's answer on `world/info`: what agents and monitor need to join the run, which
    world serves it (`world`: its zenoh session id) and, for a world that resumed the run from a
    log, from which tick and log (`resumed`: {"tick": T, "log": name}; empty otherwise); the
    steering law (`law`: {"name", "version", "params"}, tether.laws.Chosen.describe; empty:
    tether's own in mode params["bound"]) and the world's `deadline` (seconds; 0: not said)."""

    run: str
    robots: int
    dim: int
    ticks: int
    seed: int
    params: dict
    scenario: dict
    world: str = ""
    resumed: dict = dc_field(default_factory=dict)
    law: dict = dc_field(default_factory=dict)
    deadline: float = 0.0
    total: int = 0  # robots that ever were, newcomers included (0: `robots`; §VII)
    departed: tuple = ()  # the robots that left the group

    @property
    def known(self) -> int:
        """The robots of the run so far, those that joined included: robot indices are below it."""
        return max(self.robots, self.total)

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
                "resumed": dict(self.resumed),
                "law": dict(self.law),
                "deadline": self.deadline,
                "total": self.total,
                "departed": list(self.departed),
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> RunInfo:
        data = unpack(payload, "info")
        robots = field(data, "robots", int)
        if not 1 <= robots <= MAX_ROBOTS:
            raise WireError(Rejection.SCHEMA, f"robots must be in [1, {MAX_ROBOTS}], got {robots}")
        try:
            Params.from_dict(field(data, "params", dict))
        except (TetherError, TypeError, ValueError) as exc:
            raise WireError(Rejection.SCHEMA, f"field 'params': {exc}") from None
        return cls(
            field(data, "run", str),
            robots,
            _dim(data),
            count(data, "ticks"),
            field(data, "seed", int),
            data["params"],
            field(data, "scenario", dict),
            field(data, "world", str) if "world" in data else "",
            _resumed(data),
            _law(data),
            number(data, "deadline") if "deadline" in data else 0.0,
            *_members(data, robots),
        )


def _law(data: dict) -> dict:
    """Optional field `law` of an info: {} or {"name": text, "version": text, "params": map}."""
    value = data.get("law", {})
    if not isinstance(value, dict) or (
        value
        and (
            set(value) != {"name", "version", "params"}
            or not isinstance(value["name"], str)
            or not isinstance(value["version"], str)
            or not isinstance(value["params"], dict)
        )
    ):
        raise WireError(Rejection.SCHEMA, "field 'law' must be {} or {name, version, params}")
    return value


def _members(data: dict, robots: int) -> tuple[int, tuple]:
    """Optional fields `total` (robots that ever were, >= robots) and `departed` of an info."""
    total = count(data, "total") if "total" in data else 0
    departed = field(data, "departed", list) if "departed" in data else []
    known = max(robots, total)
    if not (total == 0 or robots <= total <= MAX_ROBOTS) or not all(
        type(r) is int and 0 <= r < known for r in departed
    ):
        raise WireError(Rejection.SCHEMA, "fields 'total' and 'departed' are not the run's robots")
    return total, tuple(departed)


def _resumed(data: dict) -> dict:
    """Optional field `resumed` of an info: {} or {"tick": T >= 0, "log": name}."""
    value = data.get("resumed", {})
    if not isinstance(value, dict) or (value and (set(value) != {"tick", "log"} or not isinstance(value["log"], str))):
        raise WireError(Rejection.SCHEMA, "field 'resumed' must be {} or {tick, log}")
    if value:
        count(value, "tick")
    return value


@dataclass(frozen=True)
class AgentStats:
    """An agent's totals, published when the run ends or the agent leaves."""

    agent: str
    robots: list
    readings: int
    commands: int
    rejected: dict
    profile: dict = dc_field(default_factory=dict)
    law_faults: dict = dc_field(default_factory=dict)  # robot-steps its law's faults held, by reason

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
                "law_faults": dict(self.law_faults),
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> AgentStats:
        data = unpack(payload, "stats")
        return cls(
            field(data, "agent", str),
            field(data, "robots", list),
            count(data, "readings"),
            count(data, "commands"),
            counts(data, "rejected"),
            profile(data),
            counts(data, "law_faults") if "law_faults" in data else {},
        )


def _floats(data: dict, name: str) -> np.ndarray:
    """Field `name` as float64s, whatever their values (a target is judged by the world, not here)."""
    raw = field(data, name, bytes)
    if len(raw) % 8 or len(raw) > 8 * 64:
        raise WireError(Rejection.SCHEMA, f"field '{name}' holds {len(raw)} bytes, not a few float64s")
    return np.frombuffer(raw, "<f8").astype(float)


@dataclass(frozen=True, eq=False)
class Target:
    """A new target location for the leader, from a live viewer (`source` names it), forwarded by a
    monitor to the world, which judges it (`tether.model.course.check_target`: its dimension, NaN,
    the arena) and applies it at the start of its next tick."""

    target: np.ndarray
    source: str = ""

    def encode(self) -> bytes:
        return pack("target", {"target": to_bytes(self.target), "source": self.source})

    @classmethod
    def decode(cls, payload: bytes) -> Target:
        data = unpack(payload, "target")
        return cls(_floats(data, "target"), field(data, "source", str))


@dataclass(frozen=True)
class Recorded:
    """The last tick a monitor has recorded (taken in its state and written it): a world told to
    wait for its monitors starts tick k only once each has recorded tick k − lag (docs/protocol.md)."""

    tick: int

    def encode(self) -> bytes:
        return pack("recorded", {"tick": self.tick})

    @classmethod
    def decode(cls, payload: bytes) -> Recorded:
        return cls(_tick(unpack(payload, "recorded")))


@dataclass(frozen=True, eq=False)
class TargetChange:
    """The world's decision on a new target: applied from the start of `tick` (`accepted`), or
    refused for `reason`; `source` says where it came from."""

    tick: int
    target: np.ndarray
    accepted: bool
    reason: str = ""
    source: str = ""

    def encode(self) -> bytes:
        return pack(
            "retarget",
            {
                "tick": self.tick,
                "target": to_bytes(self.target),
                "accepted": self.accepted,
                "reason": self.reason,
                "source": self.source,
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> TargetChange:
        data = unpack(payload, "retarget")
        raw = field(data, "target", bytes)
        if len(raw) % 8:
            raise WireError(Rejection.SCHEMA, f"field 'target' holds {len(raw)} bytes")
        target = np.frombuffer(raw, "<f8").astype(float)  # a refused target may be anything, NaN included
        return cls(
            _tick(data), target, field(data, "accepted", bool), field(data, "reason", str), field(data, "source", str)
        )


JOIN, LEAVE = "join", "leave"


@dataclass(frozen=True, eq=False)
class GroupRequest:
    """A request that a robot join the group at `position` (world frame) or that robot `robot`
    leave it (`split`: even a cut vertex), from `source`; the world judges it
    (`tether.model.group`) at the start of its next tick."""

    kind: str
    position: np.ndarray = dc_field(default_factory=lambda: np.zeros(0))
    robot: int = -1
    split: bool = False
    source: str = ""

    def encode(self) -> bytes:
        return pack(
            "group_request",
            {
                "request": self.kind,
                "position": to_bytes(self.position),
                "robot": self.robot,
                "split": self.split,
                "source": self.source,
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> GroupRequest:
        data = unpack(payload, "group_request")
        kind = field(data, "request", str)
        if kind not in (JOIN, LEAVE):
            raise WireError(Rejection.SCHEMA, f"field 'request' must be 'join' or 'leave', got {kind[:32]!r}")
        return cls(
            kind,
            _floats(data, "position"),
            field(data, "robot", int),
            field(data, "split", bool),
            field(data, "source", str),
        )


@dataclass(frozen=True, eq=False)
class GroupChange:
    """The world's decision on a join or leave: applied from the start of `tick` (`applied`; a
    newcomer's `robot` is the index it got), or refused for `reason` (tether.model.group.Refusal)
    with `detail`; `robots` is the number of robots that ever were after it, `members` the
    number present."""

    tick: int
    kind: str
    applied: bool
    robot: int
    position: np.ndarray
    reason: str
    detail: str
    source: str
    robots: int
    members: int

    def encode(self) -> bytes:
        return pack(
            "regroup",
            {
                "tick": self.tick,
                "request": self.kind,
                "applied": self.applied,
                "robot": self.robot,
                "position": to_bytes(self.position),
                "reason": self.reason,
                "detail": self.detail,
                "source": self.source,
                "robots": self.robots,
                "members": self.members,
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> GroupChange:
        data = unpack(payload, "regroup")
        kind = field(data, "request", str)
        if kind not in (JOIN, LEAVE):
            raise WireError(Rejection.SCHEMA, f"field 'request' must be 'join' or 'leave', got {kind[:32]!r}")
        robots, robot = count(data, "robots"), field(data, "robot", int)
        applied = field(data, "applied", bool)
        if (
            not 1 <= robots <= MAX_ROBOTS
            or robot < -1
            or (applied and robot >= robots)
            or count(data, "members") > robots
        ):
            raise WireError(Rejection.SCHEMA, f"robot {robot} or members out of the run's {robots} robots")
        return cls(
            _tick(data),
            kind,
            applied,
            robot,
            _floats(data, "position"),
            field(data, "reason", str),
            field(data, "detail", str),
            field(data, "source", str),
            robots,
            count(data, "members"),
        )
