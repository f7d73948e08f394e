"""What a world needs to resume a run from a monitor's log, read in one verified pass: the run's
metadata (name, seed, ticks, scenario) and its last complete tick, the last /world/state
recorded (positions, the leader's heading and target, the robots held, the held steps so far),
with the live targets the log's world applied after it. A log written before states carried the
leader's heading has it recomputed from the leader's recorded path (tether.model.course)."""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tether.errors import TetherError
from tether.model import WorldState
from tether.model.course import Course, next_heading, toward
from tether.monitor.analysis.logfile import Log, LogError, records
from tether.monitor.log import runinfo, world
from tether.monitor.log import tether_pb2 as pb
from tether.scenario import Scenario, from_dict


@dataclass(frozen=True, eq=False)
class Checkpoint:
    """The last complete tick of a log and the run it belongs to; `targets`: the live targets
    applied after `tick`, [[tick, point], ...]; `seconds`: how long the reading took."""

    path: Path
    run: str
    seed: int
    ticks: int
    scenario: dict
    tick: int
    positions: np.ndarray
    heading: np.ndarray | None
    target: np.ndarray | None
    held: np.ndarray
    held_steps: int
    targets: list
    cut_short: bool
    seconds: float
    present: np.ndarray | None = None  # the robots in the group (None: all; §VII)

    def state(self) -> WorldState:
        """The model's state at this tick: what the log's world held when it published it (its
        joins and leaves of that tick applied)."""
        return WorldState(self.tick, self.positions, self.heading, self.target, self.present)


def _live(changes: list[pb.TargetChange]) -> dict[int, np.ndarray]:
    """The accepted live targets by tick (of several at one tick, the last is the one in force)."""
    return {c.tick: np.array(c.target, dtype=float) for c in changes if c.accepted}


def replayed(course: Course, track: list[tuple[int, np.ndarray]], live: dict[int, np.ndarray]):
    """The leader's (heading, target) at the last tick of `track` ((tick, leader position) from
    tick 0 on), as the world computed them: the course at each tick, then that tick's live target."""
    heading, target = course.heading, course.target
    for tick, position in track:
        heading, target = next_heading(course, tick, position, heading, target)
        if tick in live:
            target = live[tick]
            heading = toward(course, position, target)
    return heading, target


def checkpoint(path: str | Path) -> Checkpoint:
    """The last complete tick of the log at `path`; LogError (one line) if there is none to
    resume from: not a readable log, no run metadata, no state, or a run that finished."""
    started, path = time.perf_counter(), Path(path)
    log = Log(path)
    last, first, changes, done, track = None, None, [], None, []
    for topic, message in records(path, {world.STATE, world.TARGET, world.STATUS}, log):
        if topic == world.STATE:
            last = pb.WorldState.FromString(message.data)
            first = last.tick if first is None else first
            if not last.heading and last.leader >= 0:  # a log of states without headings
                track.append((last.tick, world.positions(last)[last.leader]))
        elif topic == world.TARGET:
            changes.append(pb.TargetChange.FromString(message.data))
        else:
            status = pb.WorldStatus.FromString(message.data)
            done = status if status.phase == "done" else done
    run, data = log.metadata.get(runinfo.RUN), log.metadata.get(runinfo.SCENARIO)
    where = f"{path}{' (cut short)' if log.cut_short else ''}"
    if not isinstance(run, dict) or not isinstance(data, dict):
        raise LogError(f"{where} has no run metadata: it is not a tether monitor's log, or was cut before it")
    if last is None:
        raise LogError(f"{where} holds no world state: there is no complete tick to resume from")
    if done is not None:
        raise LogError(f"the run in {path} finished (tick {done.tick} of {done.ticks}): there is nothing to resume")
    try:
        name, seed, ticks = str(run["run"]), int(run["seed"]), int(run["ticks"])
    except (KeyError, TypeError, ValueError):
        raise LogError(f"{path}: its run metadata lacks the run's name, seed or ticks") from None
    live = _live(changes)
    heading, target = world.heading(last), world.target_of(last)
    if heading is None and last.leader >= 0:
        heading, target = _recomputed(path, data, first, track, live, target)
    later = [[tick, point.tolist()] for tick, point in sorted(live.items()) if tick > last.tick]
    return Checkpoint(
        path,
        name,
        seed,
        ticks,
        data,
        last.tick,
        world.positions(last),
        heading,
        target,
        np.array(last.held, dtype=np.int64),
        last.held_steps,
        later,
        log.cut_short,
        time.perf_counter() - started,
        world.present(last),
    )


def _recomputed(path: Path, data: dict, first, track, live, target):
    """The heading of a log whose states do not carry it, from the leader's path since tick 0."""
    if first != 0 or [tick for tick, _ in track] != list(range(len(track))):
        raise LogError(f"{path} records no leader heading and starts at tick {first}: the heading cannot be recomputed")
    course = Course.from_scenario(scenario_of(path, data))
    heading, replayed_target = replayed(course, track, live)
    same = (target is None) == (replayed_target is None) and (target is None or np.array_equal(target, replayed_target))
    if not same:
        raise LogError(f"{path}: the leader's target in its last state is not the one its course and targets give")
    return heading, target


def scenario_of(path: Path, data: dict, targets: list | None = None) -> Scenario:
    """The log's scenario; with `targets`, those are scheduled too (they win at a tick both set)."""
    data = copy.deepcopy(data)
    data["name"] = str(data.get("name", ""))
    if targets and isinstance(data.get("leader"), dict):
        merged = {int(tick): point for tick, point in data["leader"].get("targets") or []}
        merged.update({int(tick): point for tick, point in targets})
        data["leader"]["targets"] = [[tick, point] for tick, point in sorted(merged.items())]
    try:
        return from_dict(data, source=f"the scenario of {path}")
    except TetherError as exc:
        raise LogError(str(exc)) from None
