"""One robot's controller: takes its reading, returns its command. It holds nothing but the last
tick it answered, shares nothing with other controllers, and never learns its own identity.

`Controllers` serves the controllers of one agent process together: each reading is decoded and
tick-checked by its own robot's controller, then all of them are steered in one numpy batch
(agents.batch), which computes every robot's step from that robot's reading alone, bit for bit
as if it were steered by itself."""

from __future__ import annotations

from typing import Callable, Iterable

from agents.batch import steps_batch
from agents.steering import steer
from tether.errors import WireError
from tether.params import Params
from tether.wire import Command, Reading, Rejection


class Controller:
    def __init__(self, params: Params, agent: str, dim: int):
        self.params, self.agent, self.dim = params, agent, dim
        self.last_tick = -1

    def decode(self, payload: bytes) -> Reading:
        """Decode a reading of this run's dimension at a tick after the last one (which it then
        becomes); raises WireError."""
        reading = Reading.decode(payload)
        if reading.dim != self.dim:
            raise WireError(Rejection.SCHEMA, f"reading is {reading.dim}D in a {self.dim}D run")
        if reading.tick <= self.last_tick:
            raise WireError(Rejection.WRONG_TICK, f"tick {reading.tick} after tick {self.last_tick}")
        self.last_tick = reading.tick
        return reading

    def handle(self, payload: bytes) -> Command:
        """Decode a reading and steer on it (Local Steering Strategy); raises WireError."""
        reading = self.decode(payload)
        return Command(reading.tick, steer(self.params, reading).step, self.agent)


Result = Command | WireError


class Controllers:
    """The controllers of the robots one agent process hosts, by robot id. A controller whose
    class overrides `handle` (a test double, say) is served through its `handle`, one reading at
    a time; all the others are steered in one batch."""

    def __init__(self, params: Params, agent: str, dim: int, factory: Callable[..., Controller] = Controller):
        self.params, self.agent, self.dim, self.factory = params, agent, dim, factory
        self.by_robot: dict[str, Controller] = {}

    def add(self, rid: str) -> Controller:
        controller = self.by_robot[rid] = self.factory(self.params, self.agent, self.dim)
        return controller

    def remove(self, rid: str) -> None:
        self.by_robot.pop(rid, None)

    def __contains__(self, rid: str) -> bool:
        return rid in self.by_robot

    def __len__(self) -> int:
        return len(self.by_robot)

    def decode_many(self, items: Iterable[tuple[str, bytes]]) -> list[tuple[str, Reading | Result]]:
        """Each (robot id, payload) decoded by its robot's controller, in order (so two readings of
        one robot are tick-checked one after the other): the Reading, or the WireError that
        rejects it; a controller that overrides `handle` answers at once with its Command or error."""
        out: list = []
        for rid, payload in items:
            controller = self.by_robot.get(rid)
            try:
                if controller is None:
                    raise WireError(Rejection.UNKNOWN_ROBOT, f"no controller for robot {rid!r}")
                if type(controller).handle is not Controller.handle:
                    out.append((rid, controller.handle(payload)))
                else:
                    out.append((rid, controller.decode(payload)))
            except WireError as exc:
                out.append((rid, exc))
        return out

    def steer_many(self, decoded: list[tuple[str, Reading | Result]]) -> list[tuple[str, Result]]:
        """Steer every decoded Reading in one batch; commands and errors keep their places."""
        places = [i for i, (_, item) in enumerate(decoded) if isinstance(item, Reading)]
        readings = [decoded[i][1] for i in places]
        out: list = list(decoded)
        for i, reading, step in zip(places, readings, steps_batch(self.params, readings)):
            rid = decoded[i][0]
            out[i] = (rid, step if isinstance(step, WireError) else Command(reading.tick, step, self.agent))
        return out

    def handle_many(self, items: Iterable[tuple[str, bytes]]) -> list[tuple[str, Result]]:
        """Decode and steer many readings at once: (robot id, Command or WireError) per item, in order."""
        return self.steer_many(self.decode_many(items))
