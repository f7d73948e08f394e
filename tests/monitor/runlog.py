"""Logs of a run as its world and a monitor would write them, built with the real model, law,
wire and recorder (no zenoh): live targets applied at chosen ticks, the leader's heading in every
state (or not: a log from before it was recorded), and only the ticks a monitor saw."""

import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np

from tether import law
from tether.model import fit, initial, observation, regroup, retarget, setup, transition
from tether.monitor.live.handler import Monitor
from tether.monitor.log.recorder import Recorder
from tether.monitor.log.runinfo import SUMMARY, metadata
from tether.monitor.log.scene import Scene
from tether.wire import GroupChange, RunInfo, State, Status, TargetChange, encode_command, encode_readings, keys

RUN = "unit"


def info_of(scenario, ticks: int, world: str = "w1", resumed: dict | None = None, seed: int | None = None) -> RunInfo:
    return RunInfo(
        RUN,
        scenario.robots,
        scenario.dim,
        ticks,
        scenario.seed if seed is None else seed,
        scenario.params.to_dict(),
        scenario.to_dict(),
        world,
        resumed or {},
    )


def run(
    scenario, ticks: int, live: dict | None = None, start=None, seed: int | None = None, requests: dict | None = None
):
    """(tick, key, payload) of a run as its world publishes them, and the model's state of every
    tick (after that tick's live targets, as the world publishes it). `live`: tick -> target
    applied at its start; `start`: the state to begin from (a resumed run); `requests`: tick ->
    (joins, leaves) that come live (`tether robots`), judged after the scenario's of that tick."""
    world = setup(scenario, seed)
    state = initial(scenario, world) if start is None else start
    world = fit(world, len(state.positions))  # (a resumed run's newcomers)
    n, live, requests = scenario.robots, live or {}, requests or {}
    rids = [keys.rid(i, n) for i in range(n)]
    messages, states = [(state.tick, keys.status(RUN), Status("running", state.tick, ticks, n).encode())], {}
    while True:
        decided = []
        if state.tick in scenario.request_ticks and state.tick > (-1 if start is None else start.tick):
            joins, leaves, split = scenario.requests(state.tick)  # the scenario's joins and leaves (§VII)
            world, state, decided = regroup(world, state, joins, leaves, split, "scenario")
        if state.tick in requests and state.tick > (-1 if start is None else start.tick):
            joins, leaves = requests[state.tick]
            world, state, more = regroup(world, state, joins, leaves, False, "cli")
            decided += more
        if decided:
            members = len(state.positions) if state.present is None else int(state.present.sum())
            for d in decided:
                at = np.zeros(0) if d.position is None else d.position
                change = GroupChange(
                    d.tick, d.kind, d.applied, d.robot, at, d.reason, d.detail, d.source, len(state.positions), members
                )
                messages.append((state.tick, keys.regrouped(RUN), change.encode()))
        rids += [keys.rid(i, n) for i in range(len(rids), len(state.positions))]
        if state.tick in live:
            state = retarget(world, state, np.asarray(live[state.tick], dtype=float))
            change = TargetChange(state.tick, state.target, True, "", "unit viewer")
            messages.append((state.tick, keys.retargeted(RUN), change.encode()))
        states[state.tick] = state
        leader = -1 if world.leader is None else world.leader
        payload = State(
            state.tick, state.positions, leader, target=state.target, heading=state.heading, present=state.present
        ).encode()
        messages.append((state.tick, keys.state(RUN), payload))
        if state.tick >= ticks:
            break
        readings = observation(world, state).readings
        steps = law.steer(world.params, readings).steps
        for robot, payload in enumerate(encode_readings(state.tick, readings)):
            if state.present is not None and not state.present[robot]:
                continue  # a robot that left gets no reading, and sends no command
            messages.append((state.tick, keys.reading(RUN, rids[robot]), payload))
            messages.append((state.tick, keys.command(RUN, rids[robot]), encode_command(state.tick, steps[robot], "a")))
        state = transition(world, state, steps)
    messages.append((state.tick, keys.status(RUN), Status("done", state.tick, ticks, n, 0, {}, "", 1.0).encode()))
    return messages, states


def without_headings(messages):
    """The same traffic with states that do not carry the leader's heading (an older world's)."""
    out = []
    for tick, key, payload in messages:
        if key == keys.state(RUN):
            payload = replace(State.decode(payload), heading=None).encode()
        out.append((tick, key, payload))
    return out


def write(path, info: RunInfo, messages, segment: dict | None = None, closed: bool = True) -> Monitor:
    """Record `messages` ((tick, key, payload)) as a monitor of `info` would; `closed`: with the
    MCAP summary and the monitor's own summary record (else as a killed monitor leaves it)."""
    monitor = Monitor(info)
    recorder = Recorder(path, Scene(monitor.params.d_max, monitor.rids))
    for name, data in metadata(info, {}, segment).items():
        recorder.metadata(name, data)
    for _, key, payload in messages:
        recorder.write(monitor.on_samples([(key, payload)]))
    recorder.write(monitor.close())
    if closed:
        recorder.metadata(SUMMARY, monitor.summary(str(path)))
        recorder.close()
    else:  # what a SIGKILL leaves: every chunk flushed so far, and no MCAP summary
        recorder.flush()
        cut = Path(path).read_bytes()
        recorder.close()
        Path(path).write_bytes(cut)
    return monitor


class Written:
    """Logs that several tests of a module read and none changes, each written once (by `write`)
    into `folder`; a test gets its own copy at the path it names."""

    def __init__(self, folder: Path):
        self.folder, self.made = Path(folder), {}

    def copy(self, path, name: str, info: RunInfo, messages, closed: bool = True) -> Path:
        """`path`, a copy of the log `name` (written the first time from `info` and `messages`)."""
        if name not in self.made:
            self.made[name] = self.folder / f"{len(self.made)}.mcap"
            write(self.made[name], info, messages, closed=closed)
        shutil.copyfile(self.made[name], path)
        return Path(path)


def before(messages, tick: int):
    """The messages before the state of `tick` (a world killed just before it published it: its
    target changes of `tick`, if any, are out already)."""
    return messages[: next(i for i, (t, key, _) in enumerate(messages) if key == keys.state(RUN) and t == tick)]


def ticks(messages, first: int, last: int):
    """The messages of the ticks `first`..`last` (what a monitor that saw only those recorded)."""
    return [m for m in messages if first <= m[0] <= last]
