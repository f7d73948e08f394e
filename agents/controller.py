"""One robot's controller: takes its reading, returns its command. It holds nothing but the last
tick it answered, shares nothing with other controllers, and never learns its own identity."""

from __future__ import annotations

from agents.steering import steer
from tether.errors import WireError
from tether.params import Params
from tether.wire import Command, Reading, Rejection


class Controller:
    def __init__(self, params: Params, agent: str, dim: int):
        self.params, self.agent, self.dim = params, agent, dim
        self.last_tick = -1

    def handle(self, payload: bytes) -> Command:
        """Decode a reading and steer on it (Local Steering Strategy); raises WireError."""
        reading = Reading.decode(payload)
        if reading.dim != self.dim:
            raise WireError(Rejection.SCHEMA, f"reading is {reading.dim}D in a {self.dim}D run")
        if reading.tick <= self.last_tick:
            raise WireError(Rejection.WRONG_TICK, f"tick {reading.tick} after tick {self.last_tick}")
        self.last_tick = reading.tick
        return Command(reading.tick, steer(self.params, reading).step, self.agent)
