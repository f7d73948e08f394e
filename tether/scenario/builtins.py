"""Built-in scenarios as constants in TOML-shaped dicts (docs/scenarios.md describes each), and
`resolve`, which accepts a built-in name or a .toml path, with keyword overrides."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

from tether.errors import ScenarioError, shown
from tether.params import Params
from tether.scenario.model import Scenario
from tether.scenario.parse import GENERATORS, LEADER, PARAM_FIELDS, TOP, from_dict, read

PAPER_TURNS = [[700, 50.0], [1500, 170.0], [2300, 280.0], [3000, 30.0], [3700, 210.0], [4200, 120.0]]
PAPER_ARENA = [[-60.0, 180.0], [-60.0, 120.0]]

PAPER: dict[str, Any] = {
    "name": "paper",
    "dim": 2,
    "ticks": 4633,
    "seed": 0,
    "body_frames": "random",
    "params": {"bound": "corner", "leader_speed": 0.3},
    "generator": {"kind": "scatter", "robots": 32, "links": 167},
    "leader": {"index": -1, "heading": 0.0, "turns": PAPER_TURNS, "arena": PAPER_ARENA},
}

DEADLOCK: dict[str, Any] = {
    "name": "deadlock",
    "dim": 2,
    "ticks": 200,
    "seed": 0,
    "body_frames": "random",
    "noise": "none",
    "params": {"bound": "strict"},
    "generator": {"kind": "lattice", "rows": 4, "cols": 4},
}

PAPER_3D: dict[str, Any] = {
    "name": "paper-3d",
    "dim": 3,
    "ticks": 4633,
    "seed": 0,
    "body_frames": "random",
    "params": {"bound": "corner", "leader_speed": 0.3},
    "generator": {"kind": "scatter", "robots": 32, "links": 167},
    "leader": {
        "index": -1,
        "heading": [1.0, 0.0, 0.2],
        "turns": [
            [700, [1.0, 1.0, 0.5]],
            [1500, [-1.0, 0.3, -0.4]],
            [2300, [0.2, -1.0, 0.6]],
            [3000, [1.0, 0.2, -0.8]],
            [3700, [-0.7, -0.5, 0.5]],
            [4200, [0.3, 1.0, 0.1]],
        ],
        "arena": [[-60.0, 180.0], [-60.0, 120.0], [-50.0, 70.0]],
    },
}

RNG_SPEED = 0.05
"""The leader's speed in the travel scenarios: in 10 seeds of the 4633-tick course it keeps its
full path (docs/results.md; at 0.1 units per tick one 2D seed kept only 0.86 of it)."""


def travel(base: dict, name: str) -> dict:
    """`base`'s layout, course and arena in mode 'rng' (docs/rng-bound.md) at RNG_SPEED."""
    data = copy.deepcopy(base)
    data["name"] = name
    data["params"] = {"bound": "rng", "leader_speed": RNG_SPEED}
    return data


PAPER_RNG, PAPER_3D_RNG = travel(PAPER, "paper-rng"), travel(PAPER_3D, "paper-3d-rng")

LARGE_ROBOTS = 1024
MEAN_DEGREE = 2 * 167 / 32  # the paper's initial group: 167 links among 32 robots


def large(robots: int = LARGE_ROBOTS) -> dict:
    """The paper's scenario with `robots` robots at the paper's initial mean degree; the arena is
    scaled by sqrt(robots / 32) so the group's share of it stays the paper's."""
    if isinstance(robots, bool) or not isinstance(robots, int) or robots < 2:
        raise ScenarioError("robots", f"must be an integer >= 2, got {robots!r}")
    links = min(max(round(robots * MEAN_DEGREE / 2), robots - 1), robots * (robots - 1) // 2)
    scale = max(1.0, math.sqrt(robots / 32))
    data = copy.deepcopy(PAPER)
    data["name"] = "large"
    data["generator"] = {"kind": "scatter", "robots": robots, "links": links}
    data["leader"]["arena"] = [[low * scale, high * scale] for low, high in PAPER_ARENA]
    return data


TABLES = {
    "paper": PAPER,
    "deadlock": DEADLOCK,
    "paper-3d": PAPER_3D,
    "paper-rng": PAPER_RNG,
    "paper-3d-rng": PAPER_3D_RNG,
}
BUILTINS = ("paper", "paper-rng", "deadlock", "paper-3d", "paper-3d-rng", "large")


def builtin(name: str, **overrides) -> Scenario:
    """A built-in scenario; overrides replace top-level keys (ticks, seed, ...), merge into a table
    (params={...}, generator={...}, leader={...} or leader=None), or name one field of a table
    (d0=..., robots=..., heading=...). `large` takes robots=N (default 1024)."""
    if name not in BUILTINS:
        raise ScenarioError("name", f"unknown built-in {name!r} (built-ins: {', '.join(BUILTINS)})")
    if name == "large":
        data = large(overrides.pop("robots", LARGE_ROBOTS))
    else:
        data = copy.deepcopy(TABLES[name])
    return from_dict(apply(data, overrides), source=f"built-in {name!r}")


def resolve(name_or_path, **overrides) -> Scenario:
    """A built-in by name, or a .toml scenario file by path, with `builtin`'s overrides."""
    text = str(name_or_path)
    if text in BUILTINS:
        return builtin(text, **overrides)
    path = Path(text)
    try:
        exists = path.exists()
    except OSError:  # a name too long for a file, say
        exists = False
    if path.suffix == ".toml" or exists:
        return from_dict(apply(read(path), overrides), source=text)
    raise ScenarioError("scenario", f"{shown(text)!r} is neither a built-in ({', '.join(BUILTINS)}) nor a .toml file")


def apply(data: dict, overrides: dict) -> dict:
    """Merge keyword overrides into a TOML-shaped scenario dict (returns a new dict)."""
    data = copy.deepcopy(data)
    for key, value in overrides.items():
        if isinstance(value, Params):
            value = value.to_dict()
        generator = data.get("generator") if isinstance(data.get("generator"), dict) else None
        kind = generator.get("kind") if generator else None
        if key == "generator" and isinstance(value, dict) and value.get("kind", kind) != kind:
            data["generator"] = dict(value)
            data.pop("positions", None)
        elif key in ("params", "generator", "leader") and isinstance(value, dict):
            data[key] = {**data.get(key, {}), **value}
            if key == "generator":
                data.pop("positions", None)
        elif key == "leader" and value is None:
            data.pop("leader", None)
        elif key == "law" and isinstance(value, str):
            old = data.get("law")
            old = {"name": old} if isinstance(old, str) else old
            data["law"] = old if isinstance(old, dict) and old.get("name") == value else {"name": value}
        elif key == "law_params" and isinstance(value, dict):
            old = data.get("law")
            old = {"name": old} if isinstance(old, str) else dict(old or {})
            data["law"] = {**old, "params": {**old.get("params", {}), **value}}
        elif key in TOP and key != "dim":
            data[key] = value
            data.pop({"positions": "generator", "generator": "positions"}.get(key, ""), None)
        elif key in PARAM_FIELDS:
            data.setdefault("params", {})[key] = value
        elif generator is not None and kind in GENERATORS and key in GENERATORS[kind] and key != "kind":
            generator[key] = value
        elif key in LEADER:
            data.setdefault("leader", {})[key] = value
        else:
            raise ScenarioError(key, "unknown override")
    return data
