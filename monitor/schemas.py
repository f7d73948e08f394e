"""The monitor's own channels (true state, connectivity, violations): topic names and JSON schemas,
each beside the function that builds its message.

Foxglove reads a JSON schema's `properties` to type a channel and rejects nested arrays there, so
the list-of-rows fields (`positions`, `broken_links`) are described under `patternProperties`:
`jsonschema` validates them, Foxglove leaves them untyped (Raw Messages still shows them)."""

from __future__ import annotations

import json

from monitor.check import Connectivity
from tether.wire import State

STATE_TOPIC = "/world/state"
CONNECTIVITY_TOPIC = "/monitor/connectivity"
VIOLATIONS_TOPIC = "/monitor/violations"
SCENE_TOPIC = "/scene"
EVENTS_TOPIC = "/monitor/events"

INTEGER = {"type": "integer"}
COUNT = {"type": "integer", "minimum": 0}
NUMBERS = {"type": "array", "items": {"type": "number"}}
INTEGERS = {"type": "array", "items": {"type": "integer"}}


def rows(width: tuple[int, int], items: dict, description: str) -> dict:
    return {"type": "array", "description": description,
            "items": {"type": "array", "items": items, "minItems": width[0], "maxItems": width[1]}}


def untyped(**fields: dict) -> dict:
    """`patternProperties` for fields Foxglove cannot type (arrays of arrays)."""
    return {f"^{name}$": schema for name, schema in fields.items()}


STATE_SCHEMA = {
    "title": "tether.WorldState",
    "description": "True positions before the step of `tick`, in robot order.",
    "type": "object",
    "properties": {
        "tick": {"type": "integer", "minimum": 0},
        "leader": {"type": "integer", "description": "index of the leader, -1 if none"},
        "held": {**INTEGERS, "description": "robots held still in the step that led to this state"},
        "held_steps": COUNT,
        "rejected": COUNT,
    },
    "patternProperties": untyped(positions=rows((2, 3), {"type": "number"}, "(N, dim) world-frame positions")),
    "required": ["tick", "positions", "leader"],
}

CONNECTIVITY_SCHEMA = {
    "title": "tether.Connectivity",
    "description": "Connectivity of the true state at `tick` (links within d_max) and the monitor's running "
                   "totals when it was written.",
    "type": "object",
    "properties": {
        "tick": {"type": "integer", "minimum": 0},
        "links": COUNT,
        "components": COUNT,
        "lambda2": {"type": "number", "description": "algebraic connectivity (0: disconnected), as of lambda2_tick"},
        "lambda2_tick": {"type": "integer", "description": "tick λ2 was last computed at (-1: not yet)"},
        "breaks": {**COUNT, "description": "links broken in the step that led here"},
        "held": {**COUNT, "description": "robots held still in the step that led here"},
        "held_steps": {**COUNT, "description": "world total so far"},
        "rejected": {**COUNT, "description": "messages rejected so far by the world and the monitor"},
        "violations": {**COUNT, "description": "steps over their bound found so far by the audit"},
        "unaudited": {**COUNT, "description": "readings or commands the audit could not pair so far"},
    },
    "patternProperties": untyped(broken_links=rows((2, 2), {"type": "integer"}, "robot index pairs")),
    "required": ["tick", "links", "components", "broken_links", "lambda2", "lambda2_tick"],
}

VIOLATION_SCHEMA = {
    "title": "tether.Violation",
    "description": "A commanded step longer than the bound its own reading allows (eq. 3 / eq. 10).",
    "type": "object",
    "properties": {
        "tick": {"type": "integer", "minimum": 0},
        "robot": COUNT,
        "rid": {"type": "string"},
        "agent": {"type": "string"},
        "bound": {"type": "string", "description": "the run's bound mode"},
        "length": {"type": "number", "description": "|step|"},
        "step": {**NUMBERS, "description": "the commanded body-frame step"},
    },
    "required": ["tick", "robot", "rid", "agent", "bound", "length", "step"],
}


def state_json(state: State) -> dict:
    return {"tick": state.tick, "positions": state.positions.tolist(), "leader": state.leader,
            "held": state.held.tolist(), "held_steps": state.held_steps, "rejected": state.rejected}


def connectivity_json(c: Connectivity, held: int = 0, held_steps: int = 0, rejected: int = 0,
                      violations: int = 0, unaudited: int = 0, lambda2: tuple[float, int] | None = None) -> dict:
    """`lambda2`: the last (value, tick) computed, when λ2 is not computed on every tick."""
    value, at = (c.lambda2, c.tick) if lambda2 is None else lambda2
    return {**c.to_json(), "lambda2": value if value == value else 0.0, "lambda2_tick": at if value == value else -1,
            "breaks": int(len(c.broken)), "held": held, "held_steps": held_steps,
            "rejected": rejected, "violations": violations, "unaudited": unaudited}


def dumps(message: dict) -> bytes:
    return json.dumps(message, separators=(",", ":"), allow_nan=False).encode()
