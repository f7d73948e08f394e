"""The agent's handler: takes the readings of the robots it steers and returns their commands.
It holds nothing but the last tick each robot answered, shares nothing with other agents, and
never learns a robot's identity: each robot's step comes from that robot's reading alone, all of
them steered in one batch (bit for bit as if each were steered by itself)."""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future
from concurrent.futures import TimeoutError as Late

import numpy as np

from tether import law, laws
from tether.errors import WireError
from tether.params import Params
from tether.readings import Readings
from tether.wire import Rejection, decode_readings, encode_commands
from tether.wire.robots import too_many, too_many_rows

Steer = Callable[[Params, Readings], np.ndarray]
Result = bytes | WireError
log = logging.getLogger("tether.agent")

DEADLINE_SHARE = 0.5
"""A law other than tether's own has this share of the world's deadline to answer a batch (the
rest carries the held robots' zero steps to the world in time)."""
DEFAULT_DEADLINE = 0.5  # seconds, when the world does not say its deadline


def steps(params: Params, readings: Readings) -> np.ndarray:
    """The Local Steering Strategy's steps (the default law of a Controller)."""
    return law.steer(params, readings).steps


class Worker:
    """One daemon thread that runs calls in turn: a call that never returns cannot keep the agent
    from leaving (a pool's thread would be joined at exit)."""

    def __init__(self) -> None:
        self.calls: queue.SimpleQueue = queue.SimpleQueue()
        threading.Thread(target=self._loop, daemon=True, name="tether-law").start()

    def _loop(self) -> None:
        while True:
            call = self.calls.get()
            if call is None:
                return
            function, args, future = call
            try:
                future.set_result(function(*args))
            except BaseException as exc:
                future.set_exception(exc)

    def submit(self, function, *args) -> Future:
        future: Future = Future()
        self.calls.put((function, args, future))
        return future

    def close(self) -> None:
        self.calls.put(None)


class Contained:
    """A law other than tether's own, called so that it never harms the run: in a worker thread,
    for at most `deadline` seconds, its answer checked (`tether.law.laws.contain`). A law that
    raises, returns the wrong shape, NaN or inf, or is late holds its robots still (zero steps,
    which respect eq. 3); while a late call still runs, every batch holds. Faults are counted by
    reason and logged: the first few of each, then every 1000th (`laws.Faults`)."""

    def __init__(self, chosen: laws.Chosen, deadline: float):
        self.chosen, self.deadline = chosen, deadline
        self.faults = laws.Faults()
        self.worker = Worker()
        self.late: Future | None = None

    def _fault(self, reason: str, readings: Readings, detail: str, robots: int | None = None) -> np.ndarray:
        robots = len(readings) if robots is None else robots
        if self.faults.add(reason, robots):
            log.warning(
                "law %s: %s (fault %d of this kind): %d robots hold still: %s",
                self.chosen.name,
                reason,
                self.faults.counts[reason],
                robots,
                detail,
            )
        return laws.held(readings)[0]

    def __call__(self, params: Params, readings: Readings) -> np.ndarray:
        if self.late is not None:
            if not self.late.done():
                return self._fault(laws.DEADLINE, readings, "its last call still runs")
            self.late = None
        call = self.worker.submit(self.chosen.steps, params, readings)
        try:
            returned = call.result(timeout=self.deadline)
        except Late:
            self.late = call
            return self._fault(laws.DEADLINE, readings, f"no answer in {self.deadline:g} s")
        except Exception as exc:
            return self._fault(laws.RAISED, readings, f"{type(exc).__name__}: {exc}")
        out, held, fault = laws.contain(returned, readings)
        if fault is not None:
            shape = getattr(returned, "shape", None)
            detail = f"steps of shape {shape} for {len(readings)} readings" if fault == laws.SHAPE else "NaN or inf"
            self._fault(fault, readings, detail, int(held.sum()))
        return out

    def close(self) -> None:
        self.worker.close()


def in_turn(last: int, tick: int) -> bool:
    """Whether a robot that last answered tick `last` (-1: none yet) takes a reading of `tick`:
    the next tick's alone (the world publishes every tick's reading, in order)."""
    return last < 0 or tick == last + 1


class Controller:
    """The controllers of one agent process, by robot id; `steer` is the law (replaceable in tests)."""

    def __init__(self, params: Params, agent: str, dim: int, steer: Steer = steps, robots: int | None = None):
        """`robots`: the run's, if known: a reading of as many rows or more is no robot's; `steer`:
        the law (a `Contained` one for a law other than tether's own)."""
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
        """Each (robot id, reading payload) in order: its own `command`'s payload, or the WireError
        that rejects the reading (as `answer` judges it)."""
        errors, places, ticks, steps = self.answer(items)
        results: list[Result | None] = list(errors)
        if places:
            for k, payload in zip(places, encode_commands(ticks, steps, self.agent)):
                results[k] = payload
        return results  # type: ignore[return-value]

    def answer(self, items: list[tuple[str, bytes]]) -> tuple[list[WireError | None], list[int], list[int], np.ndarray]:
        """Steer each (robot id, reading payload) in order: per item the WireError that rejects
        its reading (None: answered), and for the answered items their positions in `items`,
        ticks and steps (rows). A reading is rejected for a robot not steered here, a malformed
        reading, a tick other than the one after the robot's last: the world publishes every
        tick's reading, in order, so any other is stale, repeated or forged, and answering a far
        one would mute the robot until then."""
        results: list[WireError | None] = [None] * len(items)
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
        counts = decoded.readings.counts
        over = too_many_rows(counts, self.robots) if self.robots is not None else np.zeros(len(counts), dtype=bool)
        rids, last = [items[places[j]][0] for j in decoded.index], self.last
        if (
            not over.any()
            and len(set(rids)) == len(rids)
            and all(map(in_turn, [last[rid] for rid in rids], decoded.ticks))
        ):
            last.update(zip(rids, decoded.ticks))  # (every reading taken, each robot's one: the common case)
            if not rids:
                return results, [], [], np.zeros((0, self.dim))
            steps = self.steer(self.params, decoded.readings)
            return results, [places[j] for j in decoded.index], decoded.ticks, steps
        keep = np.ones(len(decoded.index), dtype=bool)
        for b, (j, tick) in enumerate(zip(decoded.index, decoded.ticks)):
            rid = items[places[j]][0]
            if over[b]:
                results[places[j]] = too_many(int(counts[b]))
                keep[b] = False
            elif not in_turn(last[rid], tick):
                results[places[j]] = WireError(Rejection.WRONG_TICK, f"tick {tick} after tick {last[rid]}")
                keep[b] = False
            else:
                last[rid] = tick
        if not keep.any():
            return results, [], [], np.zeros((0, self.dim))
        readings = decoded.readings if keep.all() else decoded.readings.select(keep)
        chosen = [(places[j], tick) for (j, tick), k in zip(zip(decoded.index, decoded.ticks), keep) if k]
        steps = self.steer(self.params, readings)
        return results, [k for k, _ in chosen], [tick for _, tick in chosen], steps
