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
from enum import StrEnum
from typing import NamedTuple

ROOT = "tether"
_NAME = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")
_ROBOT = re.compile(r"^r(\d{1,18})$")  # a longer id names no robot (int() of 5,000 digits raises)


class Branch(StrEnum):
    """The chunk after `tether/<run>/`: the role that writes the key (router ACL rules split on it)."""

    ROBOT = "robot"
    WORLD = "world"
    AGENT = "agent"
    MONITOR = "monitor"
    REQUEST = "request"


class Leaf(StrEnum):
    """The chunk that says what a key carries: its last (a claim's is `claim/<agent>`)."""

    READING = "reading"
    COMMAND = "command"
    CLAIM = "claim"
    STATE = "state"
    STATUS = "status"
    INFO = "info"
    ALIVE = "alive"
    TARGET = "target"
    GROUP = "group"
    STATS = "stats"
    ADOPT = "adopt"
    RECORDED = "recorded"
    COMMANDS = "commands"  # an agent's commands of one tick, every robot it answers in one message


class Kind(StrEnum):
    """What a concrete key of the contract is (`Key.kind`, from `parse`)."""

    READING = Leaf.READING  # robot/<g>/<rid>/reading
    COMMAND = Leaf.COMMAND  # robot/<g>/<rid>/command
    CLAIM = Leaf.CLAIM  # robot/<g>/<rid>/claim/<agent>[.adopt]
    STATE = Leaf.STATE  # world/state
    STATUS = Leaf.STATUS  # world/status
    INFO = Leaf.INFO  # world/info
    WORLD = Branch.WORLD  # world/alive, the world's liveliness token
    RETARGET = "retarget"  # world/target, the world's decision on a new target
    REGROUP = Leaf.GROUP  # world/group, the world's decision on a join or leave
    STATS = Leaf.STATS  # agent/<agent>/stats
    COMMANDS = Leaf.COMMANDS  # agent/<agent>/commands
    ADOPTER = Leaf.ADOPT  # agent/<agent>/adopt
    MONITOR = Branch.MONITOR  # monitor/<name>/alive
    TARGET = Leaf.TARGET  # monitor/<name>/target
    RECORDED = Leaf.RECORDED  # monitor/<name>/recorded
    REQUEST = Branch.REQUEST  # request/<source>/group


ADOPTED = "." + Leaf.ADOPT  # the suffix of an adopted claim's agent chunk (an agent id has no '.')
RANGE = "-"  # between the first and last robot ids of a claim on a run of robots ('r00000-r00255')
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
    return f"{ROOT}/{run}/{Branch.ROBOT}/{group(rid_)}/{rid_}"


def reading(run: str, rid_: str) -> str:
    return f"{_robot(run, rid_)}/{Leaf.READING}"


def command(run: str, rid_: str) -> str:
    return f"{_robot(run, rid_)}/{Leaf.COMMAND}"


def claim(run: str, rid_: str, agent: str, adopted: bool = False, last: str = "") -> str:
    """Liveliness token an agent holds while it steers robot `rid_` (with `last`, every robot from
    `rid_` to `last` of one key group, `robot/<g>/<rid_>-<last>/claim/...`: one token for a run of
    robots): `claim/<agent>` for a robot it was given (`--robots`, or every robot),
    `claim/<agent>.adopt` for one it adopted (a given robot goes before an adopted one:
    `tether.wire.claims.owner`). One chunk either way, so that every claim matches `claims(run)`
    and the router's access-control rule on `claim/*`."""
    robot = _robot(run, rid_) + (f"{RANGE}{last}" if last and last != rid_ else "")
    return f"{robot}/{Leaf.CLAIM}/{agent}" + (ADOPTED if adopted else "")


def claims(run: str) -> str:
    return f"{ROOT}/{run}/{Branch.ROBOT}/*/*/{Leaf.CLAIM}/*"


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
    return f"{ROOT}/{run}/{Branch.ROBOT}/*/*/{Leaf.COMMAND}"


def agent_commands(run: str, agent: str) -> str:
    """Agent `agent`'s commands: one message a tick carrying the step of every robot it answers."""
    return f"{ROOT}/{run}/{Branch.AGENT}/{agent}/{Leaf.COMMANDS}"


def agents_commands(run: str) -> str:
    return f"{ROOT}/{run}/{Branch.AGENT}/*/{Leaf.COMMANDS}"


def group_readings(run: str, name: str) -> str:
    """The readings of every robot of key group `name` (see `group`)."""
    return f"{ROOT}/{run}/{Branch.ROBOT}/{name}/*/{Leaf.READING}"


def adopter(run: str, agent: str) -> str:
    """Liveliness token an adopting agent holds: it takes a share of the robots no one steers."""
    return f"{ROOT}/{run}/{Branch.AGENT}/{agent}/{Leaf.ADOPT}"


def adopters(run: str) -> str:
    return f"{ROOT}/{run}/{Branch.AGENT}/*/{Leaf.ADOPT}"


def state(run: str) -> str:
    return f"{ROOT}/{run}/{Branch.WORLD}/{Leaf.STATE}"


def status(run: str) -> str:
    return f"{ROOT}/{run}/{Branch.WORLD}/{Leaf.STATUS}"


def world_alive(run: str) -> str:
    """Liveliness token the world holds while it serves the run."""
    return f"{ROOT}/{run}/{Branch.WORLD}/{Leaf.ALIVE}"


def info(run: str) -> str:
    """Queryable served by the world: the run's robots, dimension and steering parameters."""
    return f"{ROOT}/{run}/{Branch.WORLD}/{Leaf.INFO}"


def agent_stats(run: str, agent: str) -> str:
    return f"{ROOT}/{run}/{Branch.AGENT}/{agent}/{Leaf.STATS}"


def monitor(run: str, name: str) -> str:
    """Liveliness token a monitor holds; the world can wait for one before tick 0."""
    return f"{ROOT}/{run}/{Branch.MONITOR}/{name}/{Leaf.ALIVE}"


def monitors(run: str) -> str:
    return f"{ROOT}/{run}/{Branch.MONITOR}/*/{Leaf.ALIVE}"


def recorded(run: str, name: str) -> str:
    """The last tick monitor `name` has recorded; a world with --monitors keeps within its lag of it."""
    return f"{ROOT}/{run}/{Branch.MONITOR}/{name}/{Leaf.RECORDED}"


def recordeds(run: str) -> str:
    return f"{ROOT}/{run}/{Branch.MONITOR}/*/{Leaf.RECORDED}"


def everything(run: str) -> str:
    return f"{ROOT}/{run}/**"


class Key(NamedTuple):
    """A concrete key of a run: its `kind`, the robot id and index of a robot key, the agent of a
    claim, stats or adopter key, the monitor's name of a monitor key, the source of a request;
    `adopted` for an adopter's claim."""

    run: str
    kind: Kind
    rid: str = ""
    robot: int | None = None
    name: str = ""
    adopted: bool = False
    last: str = ""  # a claim on a run of robots: the last robot's id (`rid` is the first's)


def _range_claim(run: str, parts: list[str]) -> Key | None:
    """A claim on a run of robots of one key group, first before last; None for any other."""
    first, _, last = parts[4].partition(RANGE)
    lo, hi = robot_index(first), robot_index(last)
    if (
        lo is None
        or hi is None
        or not lo < hi
        or not parts[3] == group(first) == group(last)
        or len(first) != len(last)
    ):
        return None
    name, adopted = parts[6], parts[6].endswith(ADOPTED)
    return Key(run, Kind.CLAIM, first, lo, name[: -len(ADOPTED)] if adopted else name, adopted, last)


_WORLD = {Leaf.STATE: Kind.STATE, Leaf.STATUS: Kind.STATUS, Leaf.INFO: Kind.INFO, Leaf.ALIVE: Kind.WORLD}
_WORLD |= {Leaf.TARGET: Kind.RETARGET, Leaf.GROUP: Kind.REGROUP}  # world/<leaf>
_NAMED = {
    (Branch.AGENT, Leaf.STATS): Kind.STATS,
    (Branch.AGENT, Leaf.COMMANDS): Kind.COMMANDS,
    (Branch.AGENT, Leaf.ADOPT): Kind.ADOPTER,
    (Branch.MONITOR, Leaf.ALIVE): Kind.MONITOR,
    (Branch.MONITOR, Leaf.RECORDED): Kind.RECORDED,
    (Branch.MONITOR, Leaf.TARGET): Kind.TARGET,
    (Branch.REQUEST, Leaf.GROUP): Kind.REQUEST,
}  # <branch>/<name>/<leaf>


def parse(key: str) -> Key | None:
    """The Key of a concrete key of the contract, or None for any other key."""
    parts = str(key).split("/")
    if len(parts) < 4 or parts[0] != ROOT:
        return None
    run, branch = parts[1], parts[2]
    if branch == Branch.ROBOT:
        if len(parts) == 7 and parts[5] == Leaf.CLAIM and RANGE in parts[4]:
            return _range_claim(run, parts)
        if len(parts) < 6 or parts[3] != group(parts[4]):
            return None  # (a robot id in another's group names no key of the contract)
        if len(parts) == 6 and parts[5] in (Leaf.READING, Leaf.COMMAND):
            return Key(run, Kind(parts[5]), parts[4], robot_index(parts[4]))
        if len(parts) == 7 and parts[5] == Leaf.CLAIM:
            name, adopted = parts[6], parts[6].endswith(ADOPTED)
            agent = name[: -len(ADOPTED)] if adopted else name
            return Key(run, Kind.CLAIM, parts[4], robot_index(parts[4]), agent, adopted)
        return None
    if branch == Branch.WORLD and len(parts) == 4 and parts[3] in _WORLD:
        return Key(run, _WORLD[Leaf(parts[3])])
    if len(parts) == 5 and (branch, parts[4]) in _NAMED:
        return Key(run, _NAMED[Branch(branch), Leaf(parts[4])], name=parts[3])
    return None


def target(run: str, name: str) -> str:
    """A new leader target, forwarded by monitor `name` from a live viewer to the world."""
    return f"{ROOT}/{run}/{Branch.MONITOR}/{name}/{Leaf.TARGET}"


def targets(run: str) -> str:
    return f"{ROOT}/{run}/{Branch.MONITOR}/*/{Leaf.TARGET}"


def retargeted(run: str) -> str:
    """The world's decision on each new target: applied at a tick, or refused, and why."""
    return f"{ROOT}/{run}/{Branch.WORLD}/{Leaf.TARGET}"


def request(run: str, source: str) -> str:
    """A request that a robot join or leave the group (§VII), from `source` (a `tether robots`
    command, or a monitor forwarding a live viewer's)."""
    return f"{ROOT}/{run}/{Branch.REQUEST}/{source}/{Leaf.GROUP}"


def requests(run: str) -> str:
    return f"{ROOT}/{run}/{Branch.REQUEST}/*/{Leaf.GROUP}"


def regrouped(run: str) -> str:
    """The world's decision on each join or leave: applied from a tick, or refused, and why."""
    return f"{ROOT}/{run}/{Branch.WORLD}/{Leaf.GROUP}"
