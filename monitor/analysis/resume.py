"""The scenario a resumed world runs (the log's, with its live targets scheduled), and how a
scenario given again with `tether world --resume` is checked against it: every field the same,
the first one that differs named."""

from __future__ import annotations

import copy
import logging

from tether.errors import OptionError, TetherError
from tether.monitor.analysis.checkpoint import Checkpoint, scenario_of
from tether.monitor.analysis.logfile import LogError
from tether.scenario import Scenario, from_dict
from tether.scenario.builtins import apply

log = logging.getLogger("tether.world")


def resumed_scenario(ck: Checkpoint) -> Scenario:
    """The scenario a resumed world runs: the log's, with the live targets after the resumed tick
    scheduled at their ticks (so the continued run applies them as the original did)."""
    scenario = scenario_of(ck.path, ck.scenario, ck.targets)
    if ck.positions.ndim != 2 or ck.positions.shape[1] != scenario.dim or len(ck.positions) < scenario.robots:
        raise LogError(f"{ck.path}: its last state has positions of shape {ck.positions.shape}, not its scenario's")
    # (more rows than the scenario's robots: the newcomers that joined, §VII)
    return scenario


def _flat(data, at: str = "") -> dict:
    if not isinstance(data, dict):
        return {at: data}
    return {k: v for key, value in data.items() for k, v in _flat(value, f"{at}.{key}" if at else key).items()}


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def disagreement(given: Scenario, logged: Scenario, ticks: bool) -> str | None:
    """How a scenario given with --resume differs from the log's, or None: every field must be the
    same (`ticks` only if it was given), and every target it schedules must be the log's at that
    tick (the log may schedule more: the live targets of earlier resumptions)."""
    if given.name != logged.name:
        return f"it is scenario {given.name!r}, the log's is {logged.name!r}"
    mine, theirs = _flat(given.to_dict()), _flat(logged.to_dict())
    for key in sorted(set(mine) | set(theirs)):
        if key == "leader.targets" or (key == "ticks" and not ticks):
            continue
        if mine.get(key) != theirs.get(key):
            return f"field '{key}' is {_shown(mine.get(key))} here, {_shown(theirs.get(key))} in the log"
    scheduled = {tick: point.tolist() for tick, point in logged.targets}
    for tick, point in given.targets:
        if scheduled.get(tick) != point.tolist():
            return f"its target at tick {tick} is {point.tolist()}, the log's is {scheduled.get(tick)}"
    return None


def overridden(ck: Checkpoint, **overrides) -> Scenario:
    """The log's scenario with command-line overrides (None: not given), as `tether world` takes them."""
    data = copy.deepcopy(ck.scenario)
    data["name"] = str(data.get("name", ""))
    try:
        return from_dict(apply(data, {k: v for k, v in overrides.items() if v is not None}))
    except TetherError as exc:
        raise LogError(str(exc)) from None


def agreed(ck: Checkpoint, given: Scenario | None, ticks: bool, noise_seed: int | None) -> Scenario:
    """The scenario to resume with (the log's), once the scenario and seed given with --resume (None:
    none) agree with it; OptionError naming the first difference otherwise."""
    logged = resumed_scenario(ck)
    problem = None if given is None else disagreement(given, logged, ticks)
    if problem:
        raise OptionError("--resume", f"the scenario given is not the one of {ck.path}: {problem}")
    if noise_seed is not None and noise_seed != ck.seed:
        raise OptionError("--noise-seed", f"is {noise_seed}; the run of {ck.path} has seed {ck.seed}")
    cut = " (cut short: its last chunks were lost)" if ck.cut_short else ""
    log.info(
        "read %s%s in %.3f s: run %s resumes at tick %d of %d", ck.path, cut, ck.seconds, ck.run, ck.tick, ck.ticks
    )
    return logged
