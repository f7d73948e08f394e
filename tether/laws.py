"""Steering laws as plug-ins (docs/laws.md). A law is a function of one tick's `Readings` batch, the
robots' sensing parameters (`Params`: d_max, d0, Δr, Δθ, the leader's speed, ...) and its own
frozen parameters, returning one body-frame step per reading, (B, dim):

    steer(readings: Readings, params: Params, own) -> np.ndarray

Each step must come from its own reading alone (no identities, no global frame: the paper's
assumptions, which `tether.conformance.check_law` tests). tether's own bound modes (`strict`,
`corner`, `corner-all`, `safe`, `rng`) are laws of this interface (`tether.law.steer` in that mode).

A law is loaded by name: one of tether's own, an entry point of the group `tether.laws` (a
pip-installed package registers its laws there), or `module:attribute`. The attribute is a `Law`
(its own parameters' frozen dataclass, a speed cap) or a plain function of the signature above.
`choose` validates the law's parameters as `Params` validates its own; `contain` turns whatever a
law returned into steps a world may take (a fault holds its robots still: a zero step respects
eq. 3)."""

from __future__ import annotations

import dataclasses
import importlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from functools import cache
from importlib import metadata
from typing import Any

import numpy as np

from tether.errors import LawError, TetherError
from tether.params import BOUND_MODES, Params
from tether.readings import Readings

GROUP = "tether.laws"
"""The entry-point group a package registers its laws in (pyproject: [project.entry-points."tether.laws"])."""

OWN = BOUND_MODES
"""tether's own laws: the bound modes of `tether.law.steer`."""

RAISED, SHAPE, NON_FINITE, DEADLINE = "raised", "wrong_shape", "non_finite", "deadline"
FAULTS = (RAISED, SHAPE, NON_FINITE, DEADLINE)
"""Why a law's robots held still at a tick: it raised, returned the wrong shape, NaN or inf, or
took longer than its deadline (the agent's, `tether.agents.controller`)."""

Steer = Callable[[Readings, Params, Any], np.ndarray]
Cap = Callable[[Params, Any], "float | None"]


@dataclass(frozen=True)
class Law:
    """A steering law: `steer(readings, params, own)` -> steps (B, dim); `parameters`: the frozen
    dataclass of its own parameters (None: it has none; its fields' defaults give their types);
    `speed_cap(params, own)`: the longest step it ever takes (None: it declares none); `version`:
    its own, if not its distribution's."""

    steer: Steer
    parameters: type | None = None
    speed_cap: Cap | None = None
    version: str | None = None


def law(parameters: type | None = None, speed_cap: Cap | None = None, version: str | None = None):
    """Decorator: `@law(parameters=MyParams)` over a steering function makes it a `Law`."""

    def wrap(steer: Steer) -> Law:
        return Law(steer, parameters, speed_cap, version)

    return wrap


@dataclass(frozen=True, eq=False)
class Chosen:
    """A law as a run uses it: `name` as it was chosen, the `version` loaded, its own parameters
    `own` (an instance of law.parameters, or None)."""

    law: Law
    name: str
    version: str
    own: Any = None
    params: dict = field(default_factory=dict)  # `own` as plain values

    @property
    def builtin(self) -> bool:
        """One of tether's own laws (a bound mode), audited against its own bound."""
        return self.name in OWN

    def steps(self, params: Params, readings: Readings) -> np.ndarray:
        """What the law returns for `readings` (unchecked: see `contain`)."""
        return self.law.steer(readings, params, self.own)

    def cap(self, params: Params) -> float | None:
        return None if self.law.speed_cap is None else self.law.speed_cap(params, self.own)

    def describe(self) -> dict:
        """{"name", "version", "params"}: what a run's info and its log say produced it."""
        return {"name": self.name, "version": self.version, "params": dict(self.params)}


def _own(mode: str) -> Law:
    def steer(readings: Readings, params: Params, own: Any) -> np.ndarray:
        from tether.law.batch import steer as steer_mode

        chosen = params if params.bound == mode else dataclasses.replace(params, bound=mode)
        return steer_mode(chosen, readings).steps

    steer.__doc__ = f"tether's own law in bound mode {mode!r} (tether.law.steer)."
    return Law(steer, None, lambda params, own: params.v_max)


OWN_LAWS = {mode: _own(mode) for mode in OWN}


def _tether_version() -> str:
    from tether import __version__

    return __version__


@cache
def _entry_points() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=GROUP)}


def names() -> list[str]:
    """Every law that can be chosen by a bare name: tether's own, then the installed entry points."""
    return [*OWN, *sorted(set(_entry_points()) - set(OWN))]


def _module_version(module_name: str) -> str:
    top = module_name.split(".")[0]
    dists = metadata.packages_distributions().get(top)
    if dists:
        try:
            return metadata.version(dists[0])
        except metadata.PackageNotFoundError:
            pass
    module = importlib.import_module(module_name)
    return str(getattr(module, "__version__", "unversioned"))


def _as_law(obj: object, name: str) -> Law:
    if isinstance(obj, Law):
        return obj
    if callable(obj):
        return Law(obj)
    raise LawError("law.name", f"{name!r} is a {type(obj).__name__}, not a law (a tether.laws.Law or a function)")


@cache
def load(name: str) -> tuple[Law, str]:
    """The law of this name and its version: one of tether's own, an installed entry point of
    the group `tether.laws`, or `module:attribute`. LawError when there is none."""
    if not isinstance(name, str) or not name.strip():
        raise LawError("law.name", f"must be a law's name, got {name!r}")
    if name in OWN_LAWS:
        return OWN_LAWS[name], _tether_version()
    found = _entry_points().get(name)
    if found is not None:
        try:
            point = found.load()
        except Exception as exc:
            raise LawError("law.name", f"entry point {name!r} ({found.value}) fails to load: {exc}") from None
        loaded = _as_law(point, name)
        return loaded, loaded.version or (found.dist.version if found.dist is not None else "unversioned")
    module_name, colon, attribute = name.partition(":")
    if not colon:
        known = ", ".join(names())
        raise LawError("law.name", f"no law {name!r} (known: {known}; or give module:function)")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:
        raise LawError("law.name", f"cannot import {module_name!r}: {exc}") from None
    obj: object = module
    for part in attribute.split("."):
        if not hasattr(obj, part):
            raise LawError("law.name", f"module {module_name!r} has no {attribute!r}")
        obj = getattr(obj, part)
    loaded = _as_law(obj, name)
    return loaded, loaded.version or _module_version(module_name)


def _value(value: object, default: object, where: str) -> object:
    """A parameter's value checked against its field's default (a number, an integer, text, a flag)."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise LawError(where, f"must be true or false, got {value!r}")
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise LawError(where, f"must be an integer, got {value!r}")
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise LawError(where, f"must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise LawError(where, f"must be finite, got {value}")
    elif isinstance(default, str) and not isinstance(value, str):
        raise LawError(where, f"must be text, got {value!r}")
    return value


def parameters(chosen: Law, given: Mapping | None, name: str = "") -> tuple[Any, dict]:
    """The law's own parameters from `given` (None or {}: its defaults), validated as `Params` is:
    unknown names, wrong types and the dataclass's own checks are one LawError naming the field."""
    given = dict(given or {})
    kind = chosen.parameters
    if kind is None:
        if given:
            what = f"tether's own law {name!r} takes its parameters from [params]" if name in OWN else "it has none"
            raise LawError(f"law.params.{sorted(given)[0]}", f"unknown parameter ({what})")
        return None, {}
    if not dataclasses.is_dataclass(kind):
        raise LawError("law.name", f"the parameters of {name!r} are not a dataclass")
    known = {f.name: f for f in fields(kind)}
    for key in given:
        if key not in known:
            raise LawError(f"law.params.{key}", f"unknown parameter (known: {', '.join(known) or 'none'})")
        f = known[key]
        default = f.default if f.default is not dataclasses.MISSING else None
        given[key] = _value(given[key], default, f"law.params.{key}")
    try:
        own = kind(**given)
    except LawError:
        raise
    except (TetherError, TypeError, ValueError) as exc:
        problem = getattr(exc, "problem", None) or str(exc)
        where = getattr(exc, "field", None)
        raise LawError(f"law.params.{where}" if where else "law.params", problem) from None
    return own, {f: getattr(own, f) for f in known}


def choose(name: str, given: Mapping | None = None) -> Chosen:
    """The law `name` with its own parameters `given`, loaded and validated."""
    loaded, version = load(name)
    own, plain = parameters(loaded, given, name)
    return Chosen(loaded, name, version, own, plain)


def own(mode: str) -> Chosen:
    """tether's own law in bound mode `mode`."""
    return choose(mode)


def positions(readings: Readings) -> np.ndarray:
    """Every row's relative position x̂ = r̂·û in its robot's body frame (T, dim) (eq. 2), in the
    rows' own order: the helper most laws start from."""
    from tether.law.rows import unit_directions

    return readings.ranges[:, None] * unit_directions(readings.bearings)


def enclosing_centre(points: np.ndarray) -> np.ndarray:
    """The centre of the smallest circle (2D) or sphere (3D) holding `points` (n, dim) (exact,
    Welzl's algorithm; independent of the points' order). No point: the origin."""
    from tether.law.costs import farthest_target

    return farthest_target(np.asarray(points, dtype=float))


def contain(returned: object, readings: Readings) -> tuple[np.ndarray, np.ndarray, str | None]:
    """What a law `returned` for `readings`, made safe: (steps (B, dim), held (B,) bool, fault).
    A result of the wrong shape holds every robot (fault SHAPE); a row with NaN or inf holds its
    robot (NON_FINITE); held robots get a zero step, which respects eq. 3."""
    count, dim = len(readings), readings.dim
    try:
        steps = np.asarray(returned, dtype=float)
    except (TypeError, ValueError):
        steps = np.zeros(0)
    if steps.shape != (count, dim):
        return np.zeros((count, dim)), np.ones(count, dtype=bool), SHAPE if count else None
    bad = ~np.isfinite(steps).all(axis=1)
    if bad.any():
        steps = steps.copy()
        steps[bad] = 0.0
        return steps, bad, NON_FINITE
    return steps, bad, None


def held(readings: Readings) -> tuple[np.ndarray, np.ndarray]:
    """Every robot of `readings` held still: zero steps and an all-True mask."""
    return np.zeros((len(readings), readings.dim)), np.ones(len(readings), dtype=bool)


def guarded(chosen: Chosen, params: Params, readings: Readings) -> tuple[np.ndarray, np.ndarray, str | None]:
    """`contain` around one call of the law; a law that raises holds every robot (fault RAISED)."""
    try:
        returned = chosen.steps(params, readings)
    except Exception:
        return (*held(readings), RAISED if len(readings) else None)
    return contain(returned, readings)


class Faults:
    """A law's faults: the robot-steps they held still, by reason (`held`, what a summary
    reports), and which faults to log: the first FIRST of each reason, then every EVERY-th."""

    FIRST = 3
    EVERY = 1000

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}  # faults (calls of the law), by reason
        self.held: dict[str, int] = {}  # robot-steps held still, by reason

    def add(self, reason: str, robots: int) -> bool:
        """Count one fault that held `robots`; whether it is one to log."""
        n = self.counts[reason] = self.counts.get(reason, 0) + 1
        self.held[reason] = self.held.get(reason, 0) + robots
        return n <= self.FIRST or n % self.EVERY == 0

    def to_json(self) -> dict:
        return {"law_faults": dict(self.held)}
