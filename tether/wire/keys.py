"""Every zenoh key expression of a run. No key string is written anywhere else.

Keys are grouped by the role that writes them, so router ACL rules can separate roles:
the world puts `robot/*/reading` and `world/**`, agents put `robot/*/command` and `agent/**`
and declare the `robot/*/claim/*` liveliness tokens, the monitor only subscribes.
"""

from __future__ import annotations

import re

ROOT = "tether"
_RUN = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")
_ROBOT = re.compile(r"^r(\d+)$")


def check_run(run: str) -> str:
    """A run name is a single key chunk of letters, digits, '_' and '-'."""
    if not _RUN.match(run):
        raise ValueError(f"run name {run!r} must be 1-64 characters of [A-Za-z0-9_-]")
    return run


def rid(index: int, robots: int) -> str:
    """Transport address of robot `index` ('r007'); it names a key, never a neighbour."""
    return f"r{index:0{max(3, len(str(robots - 1)))}d}"


def robot_index(rid_: str) -> int | None:
    m = _ROBOT.match(rid_)
    return int(m.group(1)) if m else None


def reading(run: str, rid_: str) -> str:
    return f"{ROOT}/{run}/robot/{rid_}/reading"


def command(run: str, rid_: str) -> str:
    return f"{ROOT}/{run}/robot/{rid_}/command"


def claim(run: str, rid_: str, agent: str) -> str:
    """Liveliness token an agent holds while it steers robot `rid_`."""
    return f"{ROOT}/{run}/robot/{rid_}/claim/{agent}"


def claims(run: str, rid_: str = "*") -> str:
    return f"{ROOT}/{run}/robot/{rid_}/claim/*"


def commands(run: str) -> str:
    return f"{ROOT}/{run}/robot/*/command"


def state(run: str) -> str:
    return f"{ROOT}/{run}/world/state"


def status(run: str) -> str:
    return f"{ROOT}/{run}/world/status"


def world_alive(run: str) -> str:
    """Liveliness token the world holds while it serves the run."""
    return f"{ROOT}/{run}/world/alive"


def info(run: str) -> str:
    """Queryable served by the world: the run's robots, dimension and steering parameters."""
    return f"{ROOT}/{run}/world/info"


def agent_stats(run: str, agent: str) -> str:
    return f"{ROOT}/{run}/agent/{agent}/stats"


def monitor(run: str, name: str) -> str:
    """Liveliness token a monitor holds; the world can wait for one before tick 0."""
    return f"{ROOT}/{run}/monitor/{name}/alive"


def monitors(run: str) -> str:
    return f"{ROOT}/{run}/monitor/*/alive"


def everything(run: str) -> str:
    return f"{ROOT}/{run}/**"


def parse(key: str) -> tuple[str, str, str] | None:
    """Split a concrete key into (run, kind, name): kind is 'reading', 'command', 'state',
    'status', 'info', 'stats' or 'claim'; name is the robot id, agent id or ''."""
    parts = key.split("/")
    if len(parts) < 4 or parts[0] != ROOT:
        return None
    run = parts[1]
    if parts[2] == "robot" and len(parts) == 5 and parts[4] in ("reading", "command"):
        return run, parts[4], parts[3]
    if parts[2] == "robot" and len(parts) == 6 and parts[4] == "claim":
        return run, "claim", parts[3]
    if parts[2] == "world" and len(parts) == 4 and parts[3] in ("state", "status", "info"):
        return run, parts[3], ""
    if parts[2] == "agent" and len(parts) == 5 and parts[4] == "stats":
        return run, "stats", parts[3]
    return None
