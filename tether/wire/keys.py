"""Every zenoh key expression of a run, built and parsed here alone.

Keys are grouped by the role that writes them, so router ACL rules can separate roles: the world
puts `robot/**/reading` and `world/**`, agents put `agent/*/commands` (one message a tick with
every step they answer; `robot/**/command`, one robot's, stays for external controllers) and
`agent/**` and declare
the `robot/**/claim/*` liveliness tokens, the monitor declares `monitor/*/alive` and, serving a
live view, puts `monitor/*/target`; it puts the last tick it recorded on `monitor/*/recorded`;
whoever asks a robot to join or leave puts `request/*/group`.

A robot's keys sit in its group of GROUP robots, `robot/g<index // GROUP>/<rid>/...`: zenoh's cost
to declare a key grows with its siblings, so ten thousand robots in groups of 256 declare their
keys several times faster than side by side, and an agent subscribes to a group's readings with
one wildcard (`group_readings`) instead of one subscriber per robot.
"""

from __future__ import annotations

import re
from typing import NamedTuple

ROOT = "tether"
_NAME = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")
_ROBOT = re.compile(r"^r(\d{1,18})$")  # a longer id names no robot (int() of 5,000 digits raises)

READING, COMMAND, CLAIM, STATE, STATUS, INFO, STATS = "reading", "command", "claim", "state", "status", "info", "stats"
MONITOR, TARGET, RETARGET, ALIVE, ADOPTER = "monitor", "target", "retarget", "alive", "adopt"
REQUEST, REGROUP = "request", "group"
RECORDED = "recorded"
COMMANDS = "commands"  # an agent's commands of one tick, every robot it answers in one message
ADOPTED = ".adopt"  # the suffix of an adopted claim's agent chunk (an agent id has no '.')
GROUP = 256
"""Robots per key group (measured in bench/micro.py's `declarations`)."""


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


def group(rid_: str) -> str:
    """The key group of robot `rid_` ('g19' for 'r05000'); robot ids that name no robot index
    ('r7x') sit in group 'g' (they name no key of the contract either)."""
    index = robot_index(rid_)
    return "g" if index is None else f"g{index // GROUP}"


def _robot(run: str, rid_: str) -> str:
    return f"{ROOT}/{run}/robot/{group(rid_)}/{rid_}"


def reading(run: str, rid_: str) -> str:
    return f"{_robot(run, rid_)}/reading"


def command(run: str, rid_: str) -> str:
    return f"{_robot(run, rid_)}/command"


def claim(run: str, rid_: str, agent: str, adopted: bool = False) -> str:
    """Liveliness token an agent holds while it steers robot `rid_`: `claim/<agent>` for a robot it
    was given (`--robots`, or every robot), `claim/<agent>.adopt` for one it adopted (a given robot
    goes before an adopted one: `tether.wire.claims.owner`). One chunk either way, so that every
    claim matches `claims(run)` and the router's access-control rule on `claim/*`."""
    return f"{_robot(run, rid_)}/claim/{agent}" + (ADOPTED if adopted else "")


def claims(run: str) -> str:
    return f"{ROOT}/{run}/robot/*/*/claim/*"


def robot_of(parsed: Key, robots: int, naming: int | None = None) -> int | None:
    """The robot index a parsed robot key names in a run of `robots` robots, or None when it names
    none: an index out of range, or not the robot's own id ('r7' for 'r007'; the width is that of
    the run's first `naming` robots, default `robots`: newcomers keep it, §VII). The one check of a
    robot key the world, the agents and the monitor apply."""
    robot = parsed.robot
    if robot is None or not 0 <= robot < robots or parsed.rid != rid(robot, naming or robots):
        return None
    return robot


def commands(run: str) -> str:
    return f"{ROOT}/{run}/robot/*/*/command"


def agent_commands(run: str, agent: str) -> str:
    """Agent `agent`'s commands: one message a tick carrying the step of every robot it answers."""
    return f"{ROOT}/{run}/agent/{agent}/{COMMANDS}"


def agents_commands(run: str) -> str:
    return f"{ROOT}/{run}/agent/*/{COMMANDS}"


def group_readings(run: str, name: str) -> str:
    """The readings of every robot of key group `name` (see `group`)."""
    return f"{ROOT}/{run}/robot/{name}/*/reading"


def adopter(run: str, agent: str) -> str:
    """Liveliness token an adopting agent holds: it takes a share of the robots no one steers."""
    return f"{ROOT}/{run}/agent/{agent}/{ADOPTER}"


def adopters(run: str) -> str:
    return f"{ROOT}/{run}/agent/*/{ADOPTER}"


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


def recorded(run: str, name: str) -> str:
    """The last tick monitor `name` has recorded; a world with --monitors keeps within its lag of it."""
    return f"{ROOT}/{run}/monitor/{name}/recorded"


def recordeds(run: str) -> str:
    return f"{ROOT}/{run}/monitor/*/recorded"


def everything(run: str) -> str:
    return f"{ROOT}/{run}/**"


class Key(NamedTuple):
    """A concrete key of a run: its `kind` (READING, COMMAND, COMMANDS, CLAIM, STATE, STATUS, INFO, STATS,
    MONITOR, TARGET, RETARGET, ADOPTER, REQUEST, REGROUP, RECORDED, "world" for its liveliness token), the robot id and
    index of a robot key, the agent of a claim, stats or agent key, the monitor's name of a
    monitor key; `adopted` for an adopter's claim."""

    run: str
    kind: str
    rid: str = ""
    robot: int | None = None
    name: str = ""
    adopted: bool = False


def parse(key: str) -> Key | None:
    """The Key of a concrete key of the contract, or None for any other key."""
    parts = str(key).split("/")
    if len(parts) < 4 or parts[0] != ROOT:
        return None
    run, branch = parts[1], parts[2]
    if branch == "robot":
        if len(parts) < 6 or parts[3] != group(parts[4]):
            return None  # (a robot id in another's group names no key of the contract)
        if len(parts) == 6 and parts[5] in (READING, COMMAND):
            return Key(run, parts[5], parts[4], robot_index(parts[4]))
        if len(parts) == 7 and parts[5] == CLAIM:
            name, adopted = parts[6], parts[6].endswith(ADOPTED)
            return Key(run, CLAIM, parts[4], robot_index(parts[4]), name[: -len(ADOPTED)] if adopted else name, adopted)
        return None
    group_ = branch
    if group_ == "world" and len(parts) == 4 and parts[3] in (STATE, STATUS, INFO):
        return Key(run, parts[3])
    if group_ == "world" and len(parts) == 4 and parts[3] == TARGET:
        return Key(run, RETARGET)
    if group_ == "world" and len(parts) == 4 and parts[3] == ALIVE:
        return Key(run, "world")
    if group_ == "agent" and len(parts) == 5 and parts[4] == STATS:
        return Key(run, STATS, name=parts[3])
    if group_ == "agent" and len(parts) == 5 and parts[4] == COMMANDS:
        return Key(run, COMMANDS, name=parts[3])
    if group_ == "agent" and len(parts) == 5 and parts[4] == ADOPTER:
        return Key(run, ADOPTER, name=parts[3])
    if group_ == "world" and len(parts) == 4 and parts[3] == REGROUP:
        return Key(run, REGROUP)
    if group_ == REQUEST and len(parts) == 5 and parts[4] == REGROUP:
        return Key(run, REQUEST, name=parts[3])
    if group_ == "monitor" and len(parts) == 5 and parts[4] == ALIVE:
        return Key(run, MONITOR, name=parts[3])
    if group_ == "monitor" and len(parts) == 5 and parts[4] == RECORDED:
        return Key(run, RECORDED, name=parts[3])
    if group_ == "monitor" and len(parts) == 5 and parts[4] == TARGET:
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


def request(run: str, source: str) -> str:
    """A request that a robot join or leave the group (§VII), from `source` (a `tether robots`
    command, or a monitor forwarding a live viewer's)."""
    return f"{ROOT}/{run}/{REQUEST}/{source}/{REGROUP}"


def requests(run: str) -> str:
    return f"{ROOT}/{run}/{REQUEST}/*/{REGROUP}"


def regrouped(run: str) -> str:
    """The world's decision on each join or leave: applied from a tick, or refused, and why."""
    return f"{ROOT}/{run}/world/{REGROUP}"
