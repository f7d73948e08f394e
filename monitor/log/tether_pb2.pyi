from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional

DESCRIPTOR: _descriptor.FileDescriptor

class WorldState(_message.Message):
    __slots__ = ("tick", "dim", "positions", "leader", "held", "held_steps", "rejected", "target", "heading", "departed")
    TICK_FIELD_NUMBER: _ClassVar[int]
    DIM_FIELD_NUMBER: _ClassVar[int]
    POSITIONS_FIELD_NUMBER: _ClassVar[int]
    LEADER_FIELD_NUMBER: _ClassVar[int]
    HELD_FIELD_NUMBER: _ClassVar[int]
    HELD_STEPS_FIELD_NUMBER: _ClassVar[int]
    REJECTED_FIELD_NUMBER: _ClassVar[int]
    TARGET_FIELD_NUMBER: _ClassVar[int]
    HEADING_FIELD_NUMBER: _ClassVar[int]
    DEPARTED_FIELD_NUMBER: _ClassVar[int]
    tick: int
    dim: int
    positions: _containers.RepeatedScalarFieldContainer[float]
    leader: int
    held: _containers.RepeatedScalarFieldContainer[int]
    held_steps: int
    rejected: int
    target: _containers.RepeatedScalarFieldContainer[float]
    heading: _containers.RepeatedScalarFieldContainer[float]
    departed: _containers.RepeatedScalarFieldContainer[int]
    def __init__(self, tick: _Optional[int] = ..., dim: _Optional[int] = ..., positions: _Optional[_Iterable[float]] = ..., leader: _Optional[int] = ..., held: _Optional[_Iterable[int]] = ..., held_steps: _Optional[int] = ..., rejected: _Optional[int] = ..., target: _Optional[_Iterable[float]] = ..., heading: _Optional[_Iterable[float]] = ..., departed: _Optional[_Iterable[int]] = ...) -> None: ...

class GroupChange(_message.Message):
    __slots__ = ("tick", "request", "applied", "robot", "position", "reason", "detail", "source", "robots", "members")
    TICK_FIELD_NUMBER: _ClassVar[int]
    REQUEST_FIELD_NUMBER: _ClassVar[int]
    APPLIED_FIELD_NUMBER: _ClassVar[int]
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    POSITION_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    DETAIL_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    ROBOTS_FIELD_NUMBER: _ClassVar[int]
    MEMBERS_FIELD_NUMBER: _ClassVar[int]
    tick: int
    request: str
    applied: bool
    robot: int
    position: _containers.RepeatedScalarFieldContainer[float]
    reason: str
    detail: str
    source: str
    robots: int
    members: int
    def __init__(self, tick: _Optional[int] = ..., request: _Optional[str] = ..., applied: _Optional[bool] = ..., robot: _Optional[int] = ..., position: _Optional[_Iterable[float]] = ..., reason: _Optional[str] = ..., detail: _Optional[str] = ..., source: _Optional[str] = ..., robots: _Optional[int] = ..., members: _Optional[int] = ...) -> None: ...

class TargetChange(_message.Message):
    __slots__ = ("tick", "target", "accepted", "reason", "source")
    TICK_FIELD_NUMBER: _ClassVar[int]
    TARGET_FIELD_NUMBER: _ClassVar[int]
    ACCEPTED_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    tick: int
    target: _containers.RepeatedScalarFieldContainer[float]
    accepted: bool
    reason: str
    source: str
    def __init__(self, tick: _Optional[int] = ..., target: _Optional[_Iterable[float]] = ..., accepted: _Optional[bool] = ..., reason: _Optional[str] = ..., source: _Optional[str] = ...) -> None: ...

class Connectivity(_message.Message):
    __slots__ = ("tick", "links", "components", "lambda2", "lambda2_tick", "breaks", "broken_links", "held", "held_steps", "rejected", "violations", "unaudited", "leader_path", "centroid_path", "leader_lag", "over_eq3")
    TICK_FIELD_NUMBER: _ClassVar[int]
    LINKS_FIELD_NUMBER: _ClassVar[int]
    COMPONENTS_FIELD_NUMBER: _ClassVar[int]
    LAMBDA2_FIELD_NUMBER: _ClassVar[int]
    LAMBDA2_TICK_FIELD_NUMBER: _ClassVar[int]
    BREAKS_FIELD_NUMBER: _ClassVar[int]
    BROKEN_LINKS_FIELD_NUMBER: _ClassVar[int]
    HELD_FIELD_NUMBER: _ClassVar[int]
    HELD_STEPS_FIELD_NUMBER: _ClassVar[int]
    REJECTED_FIELD_NUMBER: _ClassVar[int]
    VIOLATIONS_FIELD_NUMBER: _ClassVar[int]
    UNAUDITED_FIELD_NUMBER: _ClassVar[int]
    LEADER_PATH_FIELD_NUMBER: _ClassVar[int]
    CENTROID_PATH_FIELD_NUMBER: _ClassVar[int]
    LEADER_LAG_FIELD_NUMBER: _ClassVar[int]
    OVER_EQ3_FIELD_NUMBER: _ClassVar[int]
    tick: int
    links: int
    components: int
    lambda2: float
    lambda2_tick: int
    breaks: int
    broken_links: _containers.RepeatedScalarFieldContainer[int]
    held: int
    held_steps: int
    rejected: int
    violations: int
    unaudited: int
    leader_path: float
    centroid_path: float
    leader_lag: float
    over_eq3: int
    def __init__(self, tick: _Optional[int] = ..., links: _Optional[int] = ..., components: _Optional[int] = ..., lambda2: _Optional[float] = ..., lambda2_tick: _Optional[int] = ..., breaks: _Optional[int] = ..., broken_links: _Optional[_Iterable[int]] = ..., held: _Optional[int] = ..., held_steps: _Optional[int] = ..., rejected: _Optional[int] = ..., violations: _Optional[int] = ..., unaudited: _Optional[int] = ..., leader_path: _Optional[float] = ..., centroid_path: _Optional[float] = ..., leader_lag: _Optional[float] = ..., over_eq3: _Optional[int] = ...) -> None: ...

class Violation(_message.Message):
    __slots__ = ("tick", "robot", "rid", "agent", "bound", "length", "step")
    TICK_FIELD_NUMBER: _ClassVar[int]
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    RID_FIELD_NUMBER: _ClassVar[int]
    AGENT_FIELD_NUMBER: _ClassVar[int]
    BOUND_FIELD_NUMBER: _ClassVar[int]
    LENGTH_FIELD_NUMBER: _ClassVar[int]
    STEP_FIELD_NUMBER: _ClassVar[int]
    tick: int
    robot: int
    rid: str
    agent: str
    bound: str
    length: float
    step: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, tick: _Optional[int] = ..., robot: _Optional[int] = ..., rid: _Optional[str] = ..., agent: _Optional[str] = ..., bound: _Optional[str] = ..., length: _Optional[float] = ..., step: _Optional[_Iterable[float]] = ...) -> None: ...

class Readings(_message.Message):
    __slots__ = ("tick", "dim", "robots", "offsets", "ranges", "bearings", "leader", "goal")
    TICK_FIELD_NUMBER: _ClassVar[int]
    DIM_FIELD_NUMBER: _ClassVar[int]
    ROBOTS_FIELD_NUMBER: _ClassVar[int]
    OFFSETS_FIELD_NUMBER: _ClassVar[int]
    RANGES_FIELD_NUMBER: _ClassVar[int]
    BEARINGS_FIELD_NUMBER: _ClassVar[int]
    LEADER_FIELD_NUMBER: _ClassVar[int]
    GOAL_FIELD_NUMBER: _ClassVar[int]
    tick: int
    dim: int
    robots: _containers.RepeatedScalarFieldContainer[int]
    offsets: _containers.RepeatedScalarFieldContainer[int]
    ranges: _containers.RepeatedScalarFieldContainer[float]
    bearings: _containers.RepeatedScalarFieldContainer[float]
    leader: int
    goal: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, tick: _Optional[int] = ..., dim: _Optional[int] = ..., robots: _Optional[_Iterable[int]] = ..., offsets: _Optional[_Iterable[int]] = ..., ranges: _Optional[_Iterable[float]] = ..., bearings: _Optional[_Iterable[float]] = ..., leader: _Optional[int] = ..., goal: _Optional[_Iterable[float]] = ...) -> None: ...

class Commands(_message.Message):
    __slots__ = ("tick", "dim", "steps", "answered", "lengths", "agent", "agents")
    TICK_FIELD_NUMBER: _ClassVar[int]
    DIM_FIELD_NUMBER: _ClassVar[int]
    STEPS_FIELD_NUMBER: _ClassVar[int]
    ANSWERED_FIELD_NUMBER: _ClassVar[int]
    LENGTHS_FIELD_NUMBER: _ClassVar[int]
    AGENT_FIELD_NUMBER: _ClassVar[int]
    AGENTS_FIELD_NUMBER: _ClassVar[int]
    tick: int
    dim: int
    steps: _containers.RepeatedScalarFieldContainer[float]
    answered: _containers.RepeatedScalarFieldContainer[bool]
    lengths: _containers.RepeatedScalarFieldContainer[float]
    agent: _containers.RepeatedScalarFieldContainer[int]
    agents: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, tick: _Optional[int] = ..., dim: _Optional[int] = ..., steps: _Optional[_Iterable[float]] = ..., answered: _Optional[_Iterable[bool]] = ..., lengths: _Optional[_Iterable[float]] = ..., agent: _Optional[_Iterable[int]] = ..., agents: _Optional[_Iterable[str]] = ...) -> None: ...

class WorldStatus(_message.Message):
    __slots__ = ("phase", "tick", "ticks", "live", "held_steps", "rejected", "reason", "seconds")
    class RejectedEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: int
        def __init__(self, key: _Optional[str] = ..., value: _Optional[int] = ...) -> None: ...
    PHASE_FIELD_NUMBER: _ClassVar[int]
    TICK_FIELD_NUMBER: _ClassVar[int]
    TICKS_FIELD_NUMBER: _ClassVar[int]
    LIVE_FIELD_NUMBER: _ClassVar[int]
    HELD_STEPS_FIELD_NUMBER: _ClassVar[int]
    REJECTED_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    SECONDS_FIELD_NUMBER: _ClassVar[int]
    phase: str
    tick: int
    ticks: int
    live: int
    held_steps: int
    rejected: _containers.ScalarMap[str, int]
    reason: str
    seconds: float
    def __init__(self, phase: _Optional[str] = ..., tick: _Optional[int] = ..., ticks: _Optional[int] = ..., live: _Optional[int] = ..., held_steps: _Optional[int] = ..., rejected: _Optional[_Mapping[str, int]] = ..., reason: _Optional[str] = ..., seconds: _Optional[float] = ...) -> None: ...

class AgentStats(_message.Message):
    __slots__ = ("agent", "robots", "readings", "commands", "rejected")
    class RejectedEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: int
        def __init__(self, key: _Optional[str] = ..., value: _Optional[int] = ...) -> None: ...
    AGENT_FIELD_NUMBER: _ClassVar[int]
    ROBOTS_FIELD_NUMBER: _ClassVar[int]
    READINGS_FIELD_NUMBER: _ClassVar[int]
    COMMANDS_FIELD_NUMBER: _ClassVar[int]
    REJECTED_FIELD_NUMBER: _ClassVar[int]
    agent: str
    robots: _containers.RepeatedScalarFieldContainer[str]
    readings: int
    commands: int
    rejected: _containers.ScalarMap[str, int]
    def __init__(self, agent: _Optional[str] = ..., robots: _Optional[_Iterable[str]] = ..., readings: _Optional[int] = ..., commands: _Optional[int] = ..., rejected: _Optional[_Mapping[str, int]] = ...) -> None: ...
