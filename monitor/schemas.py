"""JSON schemas of the log's channels, each beside the function that builds its message."""

from __future__ import annotations

import json

from monitor.check import Connectivity
from tether.wire import State

STATE_TOPIC = "/world/state"
CONNECTIVITY_TOPIC = "/monitor/connectivity"

STATE_SCHEMA = {
    "title": "tether.WorldState",
    "description": "True positions before the step of `tick`, in robot order.",
    "type": "object",
    "properties": {
        "tick": {"type": "integer", "minimum": 0},
        "positions": {"type": "array", "items": {"type": "array", "items": {"type": "number"},
                                                 "minItems": 2, "maxItems": 3}},
        "leader": {"type": "integer", "description": "index of the leader, -1 if none"},
        "held": {"type": "array", "items": {"type": "integer"},
                 "description": "robots held still in the step that led to this state"},
        "held_steps": {"type": "integer"},
        "rejected": {"type": "integer"},
    },
    "required": ["tick", "positions", "leader"],
}

CONNECTIVITY_SCHEMA = {
    "title": "tether.Connectivity",
    "description": "Connectivity of the true state at `tick` (links within d_max).",
    "type": "object",
    "properties": {
        "tick": {"type": "integer", "minimum": 0},
        "links": {"type": "integer", "minimum": 0},
        "components": {"type": "integer", "minimum": 0},
        "broken_links": {"type": "array", "items": {"type": "array", "items": {"type": "integer"},
                                                    "minItems": 2, "maxItems": 2}},
        "lambda2": {"type": "number"},
    },
    "required": ["tick", "links", "components", "broken_links", "lambda2"],
}


def state_json(state: State) -> dict:
    return {"tick": state.tick, "positions": state.positions.tolist(), "leader": state.leader,
            "held": state.held.tolist(), "held_steps": state.held_steps, "rejected": state.rejected}


def connectivity_json(c: Connectivity) -> dict:
    return c.to_json()


def dumps(message: dict) -> bytes:
    return json.dumps(message, separators=(",", ":"), allow_nan=False).encode()
