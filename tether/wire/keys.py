"""Every zenoh key expression of a run, built and parsed here alone.

Keys are grouped by the role that writes them, so router ACL rules can separate roles: the world
puts `robot/*/reading` and `world/**`, agents put `robot/*/command` and `agent/**` and declare
the `robot/*/claim/*` liveliness tokens, the monitor declares `monitor/*/alive` and, serving a
live view, puts `monitor/*/target`.
"""

from __future__ import annotations

import re
from typing import NamedTuple

ROOT = "tether"
_NAME = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")
_ROBOT = re.compile(r"^r(\d{1,18})$")  # a longer id names no robot (int() of 5,000 digits raises)

READING, COMMAND, CLAIM, STATE, STATUS, INFO, STATS = "reading", "command", "claim", "state", "status", "info", "stats"
MONITOR, TARGET, RETARGET = "monitor", "target", "retarget"


def check_name(name: str, what: str = "run name") -> str:
    """A run, agent or monitor name is one key chunk of letters, digits, '_' and '-'."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"{what} {name!r} must be 1-64 characters of [A-Za-z0-9_-]")
    return name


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


class Key(NamedTuple):
    """A concrete key of a run: its `kind` (READING, COMMAND, CLAIM, STATE, STATUS, INFO, STATS,
    MONITOR), the robot id and index of a robot key, the agent of a claim or stats key, the
    monitor's name of a monitor key."""

    run: str
    kind: str
    rid: str = ""
    robot: int | None = None
    name: str = ""


def parse(key: str) -> Key | None:
    """The Key of a concrete key of the contract, or None for any other key."""
    parts = str(key).split("/")
    if len(parts) < 4 or parts[0] != ROOT:
        return None
    run, group = parts[1], parts[2]
    if group == "robot" and len(parts) == 5 and parts[4] in (READING, COMMAND):
        return Key(run, parts[4], parts[3], robot_index(parts[3]))
    if group == "robot" and len(parts) == 6 and parts[4] == CLAIM:
        return Key(run, CLAIM, parts[3], robot_index(parts[3]), parts[5])
    if group == "world" and len(parts) == 4 and parts[3] in (STATE, STATUS, INFO):
        return Key(run, parts[3])
    if group == "world" and len(parts) == 4 and parts[3] == TARGET:
        return Key(run, RETARGET)
    if group == "world" and len(parts) == 4 and parts[3] == "alive":
        return Key(run, "world")
    if group == "agent" and len(parts) == 5 and parts[4] == STATS:
        return Key(run, STATS, name=parts[3])
    if group == "monitor" and len(parts) == 5 and parts[4] == "alive":
        return Key(run, MONITOR, name=parts[3])
    if group == "monitor" and len(parts) == 5 and parts[4] == TARGET:
        return Key(run, TARGET, name=parts[3])
    return None


def target(run: str, name: str) -> str:
    """A new leader target, forwarded by monitor `name` from a live viewer to the world."""
    return f"{ROOT}/{run}/monitor/{name}/target"


def targets(run: str) -> str:
    return f"{ROOT}/{run}/monitor/*/target"


def retargeted(run: str) -> str:
    """The world's decision on each new target: applied at a tick, or refused, and why."""
    return f"{ROOT}/{run}/world/target"
