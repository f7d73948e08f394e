"""One robot's controller: takes its reading, returns its command. It holds nothing but the last
tick it answered, shares nothing with other controllers, and never learns its own identity.

`Controllers` serves the controllers of one agent process together: each reading is decoded and
tick-checked by its own robot's controller, then all of them are steered in one numpy batch
(agents.batch), which computes every robot's step from that robot's reading alone, bit for bit
as if it were steered by itself."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from agents.batch import steps_rows
from agents.steering import steer
from tether.errors import WireError
from tether.params import Params
from tether.wire import Command, Reading, Rejection
from tether.wire.batch import Rows, decode_readings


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

    def decode_many(self, items: Iterable[tuple[str, bytes]]) -> "Decoded":
        """Each (robot id, payload) decoded and tick-checked by its robot's controller, in order (so
        two readings of one robot are checked one after the other), all readings in one batch
        (tether.wire.batch); a controller that overrides `handle` answers at once."""
        items = list(items)
        decoded = Decoded(items, [None] * len(items))
        places, payloads = [], []
        for k, (rid, payload) in enumerate(items):
            controller = self.by_robot.get(rid)
            if controller is None:
                decoded.results[k] = WireError(Rejection.UNKNOWN_ROBOT, f"no controller for robot {rid!r}")
            elif type(controller).handle is not Controller.handle:
                try:
                    decoded.results[k] = controller.handle(payload)
                except WireError as exc:
                    decoded.results[k] = exc
            else:
                places.append(k)
                payloads.append(payload)
        rows = decode_readings(payloads, self.dim)
        for j, exc in rows.errors.items():
            decoded.results[places[j]] = exc
        keep = np.ones(len(rows.index), dtype=bool)
        for b, (j, tick) in enumerate(zip(rows.index, rows.ticks)):
            controller = self.by_robot[items[places[j]][0]]
            if tick <= controller.last_tick:
                decoded.results[places[j]] = WireError(Rejection.WRONG_TICK, f"tick {tick} after tick {controller.last_tick}")
                keep[b] = False
            else:
                controller.last_tick = tick
        decoded.rows = rows if keep.all() else rows.select(keep)
        decoded.places = [places[j] for j in decoded.rows.index]
        return decoded

    def steer_many(self, decoded: "Decoded") -> list[tuple[str, Result]]:
        """Steer every decoded reading in one batch; commands and errors keep their places."""
        rows, results = decoded.rows, list(decoded.results)
        if rows is not None and rows.index:
            steps, errors = steps_rows(self.params, self.dim, rows.counts, rows.ranges, rows.bearings,
                                       rows.goals, rows.leaders)
            for b, (k, tick, error) in enumerate(zip(decoded.places, rows.ticks, errors)):
                results[k] = error if error is not None else Command(tick, steps[b], self.agent)
        return [(rid, result) for (rid, _), result in zip(decoded.items, results)]

    def handle_many(self, items: Iterable[tuple[str, bytes]]) -> list[tuple[str, Result]]:
        """Decode and steer many readings at once: (robot id, Command or WireError) per item, in order."""
        return self.steer_many(self.decode_many(items))


@dataclass
class Decoded:
    """Readings of a batch, decoded: the items, a result per item so far (a Command or WireError
    already decided, or None), and the rows still to steer with their items' places."""

    items: list
    results: list
    rows: Rows | None = None
    places: list = field(default_factory=list)
