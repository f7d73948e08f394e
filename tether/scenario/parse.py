"""Scenario files (TOML, format in docs/scenarios.md) and their dict form: strict keys, types and ranges."""

from __future__ import annotations

import tomllib
from dataclasses import fields
from pathlib import Path

from tether import laws
from tether.errors import ParamsError, ScenarioError
from tether.model.course import REACH
from tether.params import Params
from tether.scenario import checks
from tether.scenario.generators import lattice, scatter
from tether.scenario.model import DEFAULT_TICKS, Scenario

TOP = (
    "name",
    "dim",
    "ticks",
    "seed",
    "body_frames",
    "noise",
    "params",
    "positions",
    "generator",
    "leader",
    "join",
    "leave",
    "law",
)
LAW = ("name", "params")
LEADER = ("index", "heading", "turns", "arena", "target", "reach", "targets")
GENERATORS = {
    "scatter": ("kind", "robots", "links", "box", "center"),
    "lattice": ("kind", "rows", "cols", "spacing", "layers"),
}
PARAM_TEXT = ("bound", "cost", "certificate", "follower_certificate", "step_rule")
MAX_ROBOTS = 1_000_000
PARAM_FIELDS = tuple(f.name for f in fields(Params))


def read(path) -> dict:
    """The raw TOML table of a scenario file (`name` defaults to the file's stem)."""
    source = str(path)
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError("file", "no such file", source) from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError("file", f"cannot read: {e.strerror if isinstance(e, OSError) else e}", source) from None
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError("file", f"not valid TOML: {e}", source) from None
    data.setdefault("name", Path(path).stem)
    return data


def load(path) -> Scenario:
    """Read and validate a TOML scenario file; errors name the file and the field."""
    return from_dict(read(path), str(path))


def from_dict(data: dict, source: str | None = None) -> Scenario:
    """Build a Scenario from a TOML-shaped dict (or `Scenario.to_dict()` output); None counts as absent."""
    try:
        return _build(data)
    except ScenarioError as e:
        if source is None or e.source is not None:
            raise
        raise type(e)(e.field, e.problem, source) from None


def params_of(data) -> Params:
    values = checks.table(data, "params", PARAM_FIELDS, TOP)
    for key, value in values.items():
        values[key] = (
            checks.text(value, f"params.{key}") if key in PARAM_TEXT else checks.number(value, f"params.{key}")
        )
    try:
        return Params(**values)
    except ParamsError as e:
        raise ParamsError(f"params.{e.field}", e.problem) from None


def law_of(data) -> laws.Chosen | None:
    """The [law] table (`name`, `params`), or `law = "NAME"`: the law loaded, its parameters
    validated (LawError naming the field); None when absent."""
    if data is None:
        return None
    if isinstance(data, str):
        data = {"name": data}
    values = checks.table(data, "law", LAW, TOP)
    if "name" not in values:
        raise ScenarioError(
            "law.name", "missing: the law's name (one of tether's own, an entry point, module:function)"
        )
    given = values.get("params", {})
    if not isinstance(given, dict):
        raise ScenarioError("law.params", f"must be a table, got {checks.kind(given)}")
    return laws.choose(checks.text(values["name"], "law.name"), given)


def _build(data) -> Scenario:
    top = checks.table(data, "", TOP)
    dim = checks.integer(top.get("dim", 2), "dim")
    if dim not in (2, 3):
        raise ScenarioError("dim", f"must be 2 or 3, got {dim}")
    params = params_of(top.get("params", {}))
    seed = checks.integer(top.get("seed", 0), "seed", low=0)
    if "positions" in top and "generator" in top:
        raise ScenarioError("positions", "give either positions or a [generator] table, not both")
    if "positions" in top:
        positions = checks.matrix(top["positions"], "positions", dim)
    elif "generator" in top:
        positions = generate(top["generator"], dim, params, seed)
    else:
        raise ScenarioError("positions", "missing: give positions = [[x, y], ...] or a [generator] table")
    leader = checks.table(top.get("leader", {}), "leader", LEADER, TOP)
    return Scenario(
        name=top.get("name", "scenario"),
        dim=dim,
        params=params,
        positions=positions,
        leader=leader.get("index"),
        heading=leader.get("heading"),
        turns=leader.get("turns", ()),
        arena=leader.get("arena"),
        target=leader.get("target"),
        reach=leader.get("reach", REACH),
        targets=leader.get("targets", ()),
        ticks=top.get("ticks", DEFAULT_TICKS),
        seed=seed,
        body_frames=top.get("body_frames", "random"),
        noise=top.get("noise", "uniform"),
        law=law_of(top.get("law")),
        joins=top.get("join", ()),
        leaves=top.get("leave", ()),
    )


def generate(data, dim: int, params: Params, seed: int):
    """Positions from a [generator] table: `scatter` (random, connected, target links) or `lattice`."""
    if not isinstance(data, dict):
        raise ScenarioError("generator", f"must be a table, got {checks.kind(data)}")
    kind = checks.choice(data.get("kind"), "generator.kind", tuple(GENERATORS)) if "kind" in data else None
    if kind is None:
        raise ScenarioError("generator.kind", f"missing: one of {', '.join(GENERATORS)}")
    gen = checks.table(data, "generator", GENERATORS[kind], TOP)
    if kind == "scatter":
        for key in ("robots", "links"):
            if key not in gen:
                raise ScenarioError(f"generator.{key}", 'missing (required by kind = "scatter")')
        robots = checks.integer(gen["robots"], "generator.robots", low=1, high=MAX_ROBOTS)
        links = checks.integer(gen["links"], "generator.links", low=0)
        box = None
        if "box" in gen:
            box = checks.vector(gen["box"], "generator.box", dim)
            for k, side in enumerate(box):
                checks.positive(side, f"generator.box[{k}]")
        center = checks.vector(gen["center"], "generator.center", dim) if "center" in gen else None
        return scatter(robots, links, dim, params.d_max, seed, box=box, center=center)
    for key in ("rows", "cols"):
        if key not in gen:
            raise ScenarioError(f"generator.{key}", 'missing (required by kind = "lattice")')
    rows = checks.integer(gen["rows"], "generator.rows", low=1)
    cols = checks.integer(gen["cols"], "generator.cols", low=1)
    spacing = checks.positive(gen["spacing"], "generator.spacing") if "spacing" in gen else params.d_m
    if "layers" in gen and dim == 2:
        raise ScenarioError("generator.layers", "only for dim = 3")
    layers = checks.integer(gen.get("layers", 1), "generator.layers", low=1) if dim == 3 else None
    return lattice(rows, cols, spacing, layers)
