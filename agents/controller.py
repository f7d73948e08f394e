"""The agent's handler: takes the readings of the robots it steers and returns their commands.
It holds nothing but the last tick each robot answered, shares nothing with other agents, and
never learns a robot's identity: each robot's step comes from that robot's reading alone, all of
them steered in one batch (bit for bit as if each were steered by itself)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from tether import law
from tether.errors import WireError
from tether.params import Params
from tether.readings import Readings
from tether.wire import Rejection, decode_readings, encode_commands
from tether.wire.robots import too_many, too_many_rows

Steer = Callable[[Params, Readings], np.ndarray]
Result = bytes | WireError


def steps(params: Params, readings: Readings) -> np.ndarray:
    """The Local Steering Strategy's steps (the default law of a Controller)."""
    return law.steer(params, readings).steps


class Controller:
    """The controllers of one agent process, by robot id; `steer` is the law (replaceable in tests)."""

    def __init__(self, params: Params, agent: str, dim: int, steer: Steer = steps, robots: int | None = None):
        """`robots`: the run's, if known: a reading of as many rows or more is no robot's."""
        self.params, self.agent, self.dim, self.steer, self.robots = params, agent, dim, steer, robots
        self.last: dict[str, int] = {}  # robot id -> the last tick it answered (-1: none yet)

    def add(self, rid: str) -> None:
        self.last[rid] = -1

    def restart(self) -> None:
        """Forget the last ticks: the world went and came back (its readings start a new sequence)."""
        self.last = dict.fromkeys(self.last, -1)

    def remove(self, rid: str) -> None:
        self.last.pop(rid, None)

    def __contains__(self, rid: str) -> bool:
        return rid in self.last

    def __len__(self) -> int:
        return len(self.last)

    def handle(self, items: list[tuple[str, bytes]]) -> list[Result]:
        """Each (robot id, reading payload) in order: its command's payload, or the WireError
        that rejects the reading (a robot not steered here, a malformed reading, a tick other than
        the one after the robot's last: the world publishes every tick's reading, in order, so any
        other is stale, repeated or forged, and answering a far one would mute the robot until
        then)."""
        results: list[Result | None] = [None] * len(items)
        places, payloads = [], []
        for k, (rid, payload) in enumerate(items):
            if rid in self.last:
                places.append(k)
                payloads.append(payload)
            else:
                results[k] = WireError(Rejection.UNKNOWN_ROBOT, f"no controller for robot {rid!r}")
        decoded = decode_readings(payloads, self.dim)
        for j, exc in decoded.errors.items():
            results[places[j]] = exc
        keep = np.ones(len(decoded.index), dtype=bool)
        counts = decoded.readings.counts
        over = too_many_rows(counts, self.robots) if self.robots is not None else np.zeros(len(counts), dtype=bool)
        for b, (j, tick) in enumerate(zip(decoded.index, decoded.ticks)):
            rid = items[places[j]][0]
            if over[b]:
                results[places[j]] = too_many(int(counts[b]))
                keep[b] = False
            elif self.last[rid] >= 0 and tick != self.last[rid] + 1:
                results[places[j]] = WireError(Rejection.WRONG_TICK, f"tick {tick} after tick {self.last[rid]}")
                keep[b] = False
            else:
                self.last[rid] = tick
        if keep.any():
            readings = decoded.readings if keep.all() else decoded.readings.select(keep)
            chosen = [(places[j], tick) for (j, tick), k in zip(zip(decoded.index, decoded.ticks), keep) if k]
            payloads = encode_commands([tick for _, tick in chosen], self.steer(self.params, readings), self.agent)
            for (k, _), payload in zip(chosen, payloads):
                results[k] = payload
        return results  # type: ignore[return-value]
