"""The open group (paper §VII): robots join and leave a running simulation, judged here alone.

"New members [are] accepted to the group very easily" and "the departure of some members [...]
does not cause any problems [...] as long as they do not break the overall connectivity". The
world applies a request at the start of a tick only if it keeps Theorem 1's premise, a connected
group; every process that judges a request (the world, `tether sim`, the tools) imports these
functions. A refusal is a `Refused(reason, detail)`: the reason is a `Refusal`, counted in the
summary; the detail is one line for a person.

- A newcomer must be a finite point of the run's dimension, inside the leader's arena (if the run
  has one), distinct from every present robot, and within d_m = d_max − Δr (eq. 1) of at least one
  present robot: then the link is there whatever the sensing error. Newcomers of one tick are
  judged in order, each against the group with the ones accepted before it.
- A leaving robot must be a present robot, not the leader (the course is the leader's: the run
  would have no one to follow, so its departure is refused), not the last robot, and not a cut
  vertex of the present link graph (it would split the group; refused with the sizes of the parts
  it would leave, unless `split` is set). Leaves of one tick are judged in order.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from tether import geometry


class Refusal(StrEnum):
    """Every reason a request can be refused for."""

    MALFORMED = "malformed"
    DIMENSION = "dimension"
    NOT_FINITE = "not_finite"
    OUTSIDE = "outside_arena"
    COINCIDES = "coincides"
    OUT_OF_RANGE = "out_of_range"
    UNKNOWN = "unknown_robot"
    DEPARTED = "departed"
    REPEATED = "repeated"
    LEADER = "leader"
    LAST = "last_robot"
    CUT_VERTEX = "cut_vertex"


class Refused(ValueError):
    """A request the world refuses: `reason` (a `Refusal`) and a one-line `detail`."""

    def __init__(self, reason: Refusal, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason, self.detail = reason, detail


@dataclass(frozen=True, eq=False)
class Group:
    """Who is present: positions (N, dim) of every robot that ever was (index = robot), the
    mask of those present, and the leader (None: none)."""

    positions: np.ndarray
    present: np.ndarray
    leader: int | None = None

    @property
    def members(self) -> np.ndarray:
        return np.flatnonzero(self.present)


def present_links(positions: np.ndarray, present: np.ndarray | None, d_max: float) -> np.ndarray:
    """The links (i, j), i < j, sorted, among present robots, in robot indices (geometry.links's
    over the present rows)."""
    if present is None or present.all():
        return geometry.links(positions, d_max)
    kept = np.flatnonzero(present)
    return kept[geometry.links(positions[kept], d_max)].reshape(-1, 2)


def cut_vertices(robots: int, pairs: np.ndarray, members: np.ndarray | None = None) -> np.ndarray:
    """The cut vertices (articulation points) of the graph on `members` (default: all of
    0..robots-1) with edges `pairs`: the vertices whose removal leaves more components than
    before. Tarjan's low-link, iterative; sorted indices."""
    members = np.arange(robots) if members is None else np.asarray(members, dtype=np.int64)
    neighbours: dict[int, list[int]] = {int(m): [] for m in members}
    for i, j in np.asarray(pairs, dtype=np.int64).reshape(-1, 2).tolist():
        neighbours[i].append(j)
        neighbours[j].append(i)
    order: dict[int, int] = {}
    low: dict[int, int] = {}
    cuts: set[int] = set()
    for root in neighbours:
        if root in order:
            continue
        order[root] = low[root] = len(order)
        children = 0
        stack = [(root, -1, iter(neighbours[root]))]
        while stack:
            v, parent, it = stack[-1]
            advanced = False
            for w in it:
                if w not in order:
                    order[w] = low[w] = len(order)
                    stack.append((w, v, iter(neighbours[w])))
                    if v == root:
                        children += 1
                    advanced = True
                    break
                if w != parent:
                    low[v] = min(low[v], order[w])
            if advanced:
                continue
            stack.pop()
            if parent >= 0:
                low[parent] = min(low[parent], low[v])
                if parent != root and low[v] >= order[parent]:
                    cuts.add(parent)
        if children > 1:
            cuts.add(root)
    return np.array(sorted(cuts), dtype=np.int64)


def split_sizes(robots: int, pairs: np.ndarray, members: np.ndarray, robot: int) -> list[int]:
    """The sizes of the components the members other than `robot` form without it, largest first."""
    rest = np.setdiff1d(members, [robot])
    keep = (pairs != robot).all(axis=1)
    index = np.full(robots, -1, dtype=np.int64)
    index[rest] = np.arange(len(rest))
    _, labels = geometry.components(len(rest), index[pairs[keep]].reshape(-1, 2))
    return sorted(np.bincount(labels, minlength=1).tolist(), reverse=True) if len(rest) else []


def judge_join(
    group: Group, position, d_m: float, arena: np.ndarray | None = None, tolerance: float = 0.0
) -> np.ndarray:
    """The newcomer's position as a float array, or raise Refused."""
    dim = group.positions.shape[1]
    try:
        point = np.array(position, dtype=float)
    except (TypeError, ValueError):
        raise Refused(Refusal.MALFORMED, f"a position is {dim} numbers, got {str(position)[:60]!r}") from None
    if point.ndim != 1:
        raise Refused(Refusal.MALFORMED, f"a position is {dim} numbers, got shape {point.shape}")
    if len(point) != dim:
        raise Refused(Refusal.DIMENSION, f"this run is {dim}D, got {len(point)} coordinates")
    if not np.isfinite(point).all():
        raise Refused(Refusal.NOT_FINITE, f"coordinates must be finite, got {point.tolist()}")
    if arena is not None:
        outside = (point < arena[:, 0]) | (point > arena[:, 1])
        if outside.any():
            axis = int(np.argmax(outside))
            raise Refused(
                Refusal.OUTSIDE, f"{point.tolist()} is outside the arena on axis {axis} {arena[axis].tolist()}"
            )
    members = group.members
    if not len(members):
        raise Refused(Refusal.OUT_OF_RANGE, "no robot is present to join")
    gaps = np.sqrt(((group.positions[members] - point) ** 2).sum(axis=1))
    nearest = int(np.argmin(gaps))
    if gaps[nearest] <= tolerance:
        raise Refused(Refusal.COINCIDES, f"{point.tolist()} coincides with robot {int(members[nearest])}")
    if not gaps[nearest] <= d_m:
        raise Refused(
            Refusal.OUT_OF_RANGE,
            f"{point.tolist()} is {gaps[nearest]:.6g} from the nearest robot {int(members[nearest])}, "
            f"beyond d_m = {d_m:g}: it would join disconnected",
        )
    return point


def judge_leave(group: Group, robot, d_max: float, split: bool = False, pairs: np.ndarray | None = None) -> int:
    """The leaving robot's index, or raise Refused. `pairs`: the present links if known."""
    if isinstance(robot, (bool, np.bool_)) or not isinstance(robot, (int, np.integer)):
        raise Refused(Refusal.MALFORMED, f"a robot is an index, got {str(robot)[:60]!r}")
    robot = int(robot)
    robots = len(group.positions)
    if not 0 <= robot < robots:
        raise Refused(Refusal.UNKNOWN, f"no robot {robot} in this run (0..{robots - 1})")
    if not group.present[robot]:
        raise Refused(Refusal.DEPARTED, f"robot {robot} has left already")
    if group.leader is not None and robot == group.leader:
        raise Refused(Refusal.LEADER, f"robot {robot} is the leader: the group would have no one to follow")
    members = group.members
    if len(members) == 1:
        raise Refused(Refusal.LAST, f"robot {robot} is the last robot of the group")
    if not split:
        pairs = present_links(group.positions, group.present, d_max) if pairs is None else pairs
        compact = _compact(pairs, members, robots)
        kept = compact[(pairs != robot).all(axis=1)]  # (the robot alone is then a component of its own)
        if geometry.component_count(len(members), kept) - 1 > geometry.component_count(len(members), compact):
            sizes = split_sizes(robots, pairs, members, robot)  # (union-find above: the sizes only for the detail)
            raise Refused(
                Refusal.CUT_VERTEX,
                f"robot {robot} is a cut vertex: leaving would split the group into parts of "
                f"{', '.join(map(str, sizes[:8]))}{', ...' if len(sizes) > 8 else ''} robots",
            )
    return robot


def _compact(pairs: np.ndarray, members: np.ndarray, robots: int) -> np.ndarray:
    index = np.full(robots, -1, dtype=np.int64)
    index[members] = np.arange(len(members))
    return index[pairs].reshape(-1, 2)


@dataclass(frozen=True, eq=False)
class Decision:
    """The world's decision on one request: a join (`position`, the index it got) or a leave
    (`robot`), applied from `tick` on, or refused with `reason` and `detail`."""

    tick: int
    kind: str  # "join" or "leave"
    applied: bool
    robot: int = -1
    position: np.ndarray | None = None
    reason: str = ""
    detail: str = ""
    source: str = ""

    def to_json(self) -> dict:
        out = {"tick": self.tick, "kind": self.kind, "applied": self.applied, "robot": self.robot}
        if self.position is not None:
            out["position"] = np.asarray(self.position).tolist()
        if not self.applied:
            out["reason"], out["detail"] = self.reason, self.detail
        if self.source:
            out["source"] = self.source
        return out


def regroup(
    group: Group,
    tick: int,
    joins=(),
    leaves=(),
    d_max: float = 1.0,
    d_m: float = 1.0,
    arena: np.ndarray | None = None,
    split: bool | tuple = False,
    source: str = "",
) -> tuple[Group, list[Decision]]:
    """Judge the leaves (in order), then the joins (in order) of one tick against `group`;
    returns the group after those applied and one Decision per request. `split`: apply cut-vertex
    leaves anyway (one flag for all, or one per leave). A newcomer takes the next unused index."""
    positions, present = group.positions, group.present.copy()
    decisions: list[Decision] = []
    splits = split if isinstance(split, tuple) else (split,) * len(leaves)
    if len(splits) != len(leaves):
        raise ValueError(f"{len(splits)} split flags for {len(leaves)} leaves")
    pairs = present_links(positions, present, d_max) if len(leaves) else np.zeros((0, 2), np.int64)  # (no one moves)
    for robot, force in zip(leaves, splits):
        current = Group(positions, present, group.leader)
        try:
            index = judge_leave(current, robot, d_max, split=bool(force), pairs=pairs)
        except Refused as exc:
            shown = int(robot) if isinstance(robot, (int, np.integer)) and not isinstance(robot, bool) else -1
            decisions.append(Decision(tick, "leave", False, shown, None, exc.reason, exc.detail, source))
            continue
        present[index] = False
        pairs = pairs[(pairs != index).all(axis=1)]  # the links among those still present
        decisions.append(Decision(tick, "leave", True, index, source=source))
    for position in joins:
        current = Group(positions, present, group.leader)
        try:
            point = judge_join(current, position, d_m, arena)
        except Refused as exc:
            decisions.append(Decision(tick, "join", False, -1, None, exc.reason, exc.detail, source))
            continue
        index = len(positions)
        positions = np.vstack([positions, point[None]])
        present = np.append(present, True)
        decisions.append(Decision(tick, "join", True, index, point, source=source))
    return Group(positions, present, group.leader), decisions


def tally(start: int, end: int, decisions) -> dict:
    """The summary's fields of the open group: robots at start and end, joins and leaves
    applied, refusals by reason."""
    refused: dict[str, int] = {}
    for d in decisions:
        if not d.applied:
            refused[d.reason] = refused.get(d.reason, 0) + 1
    return {
        "robots_start": start,
        "robots_end": end,
        "joins": sum(d.applied and d.kind == "join" for d in decisions),
        "leaves": sum(d.applied and d.kind == "leave" for d in decisions),
        "refusals": dict(sorted(refused.items())),
    }
