"""The log's records as typed messages: what the live monitor hands the recorder, and what the
analysis reads back. Each kind has one channel (`tether.monitor.log.channels`), with its schema
and codec side by side."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tether.connectivity import Connectivity
from tether.readings import Readings
from tether.wire import AgentStats, State, Status


@dataclass(frozen=True)
class Entry:
    """One record and the time it was logged (ns since the epoch)."""

    log_time: int
    message: object


@dataclass(frozen=True, eq=False)
class Link:
    """Connectivity of a true state and the monitor's running totals when it was written."""

    connectivity: Connectivity
    held: int
    held_steps: int
    rejected: int
    violations: int
    unaudited: int
    lambda2: float
    lambda2_tick: int
    travel: dict = field(default_factory=dict)
    over_eq3: int = 0  # a law not tether's own: its steps over eq. 3's bound so far (not violations)


@dataclass(frozen=True, eq=False)
class Frame:
    """The scene of one tick: every robot, the leader, the links."""

    tick: int
    positions: np.ndarray
    leader: int
    pairs: np.ndarray
    rid: str = ""  # the leader's id, when rows are not robot indices (robots left the group, §VII)


@dataclass(frozen=True, eq=False)
class Broken:
    """The links that broke in the step that led to `tick`, drawn between their ends now."""

    tick: int
    positions: np.ndarray
    pairs: np.ndarray


@dataclass(frozen=True, eq=False)
class Offence:
    """A commanded step over its bound (the audit's verdict), with where the robot stands."""

    tick: int
    robot: int
    rid: str
    agent: str
    bound: str
    step: np.ndarray
    position: np.ndarray | None = None

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.step))


@dataclass(frozen=True, eq=False)
class TickReadings:
    """Every reading of one tick: robot robots[b] read readings' reading b."""

    tick: int
    robots: np.ndarray
    readings: Readings


@dataclass(frozen=True, eq=False)
class TickCommands:
    """Every robot's first command of one tick: `steps` (N, dim), zero where not `answered`."""

    tick: int
    answered: np.ndarray
    steps: np.ndarray
    agents: list[str]


@dataclass(frozen=True)
class Event:
    """A line of the event log (foxglove.Log levels: 1 debug, 2 info, 3 warning, 4 error)."""

    level: int
    message: str
    name: str


DEBUG, INFO, WARNING, ERROR = 1, 2, 3, 4

__all__ = [
    "AgentStats",
    "Broken",
    "Entry",
    "Event",
    "Frame",
    "Link",
    "Offence",
    "State",
    "Status",
    "TickCommands",
    "TickReadings",
]
