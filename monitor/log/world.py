"""The world's records: /world/state (true positions), /world/status (phase and totals) and the
monitor's /monitor/connectivity of each state. Schemas: tether.proto."""

from __future__ import annotations

import numpy as np

from tether.monitor.log import records as r
from tether.monitor.log import tether_pb2 as pb
from tether.wire import GroupChange, State, Status, TargetChange

STATE, STATUS, CONNECTIVITY, TARGET = "/world/state", "/world/status", "/monitor/connectivity", "/world/target"
GROUP = "/world/group"


def state(s: State) -> pb.WorldState:
    return pb.WorldState(
        tick=s.tick,
        dim=s.positions.shape[1],
        positions=s.positions.ravel().tolist(),
        leader=s.leader,
        held=s.held.tolist(),
        held_steps=s.held_steps,
        rejected=s.rejected,
        target=[] if s.target is None else s.target.tolist(),
        heading=[] if s.heading is None else s.heading.tolist(),
        departed=[] if s.present is None else np.flatnonzero(~s.present).tolist(),
    )


def group(g: GroupChange) -> pb.GroupChange:
    return pb.GroupChange(
        tick=g.tick,
        request=g.kind,
        applied=g.applied,
        robot=g.robot,
        position=g.position.tolist(),
        reason=g.reason,
        detail=g.detail,
        source=g.source,
        robots=g.robots,
        members=g.members,
    )


def present(m: pb.WorldState) -> np.ndarray | None:
    """The robots in the group of a decoded /world/state (None: all)."""
    if not len(m.departed):
        return None
    mask = np.ones(len(m.positions) // max(m.dim, 1), dtype=bool)
    mask[np.array(m.departed, dtype=np.int64)] = False
    return mask


def target(t: TargetChange) -> pb.TargetChange:
    return pb.TargetChange(tick=t.tick, target=t.target.tolist(), accepted=t.accepted, reason=t.reason, source=t.source)


def positions(m: pb.WorldState) -> np.ndarray:
    """The (N, dim) positions of a decoded /world/state."""
    return np.array(m.positions, dtype=float).reshape(-1, m.dim)


def heading(m: pb.WorldState) -> np.ndarray | None:
    """The leader's heading of a decoded /world/state (None: not recorded)."""
    return np.array(m.heading, dtype=float) if len(m.heading) else None


def target_of(m: pb.WorldState) -> np.ndarray | None:
    """The leader's target of a decoded /world/state (None: it follows a heading)."""
    return np.array(m.target, dtype=float) if len(m.target) else None


def status(s: Status) -> pb.WorldStatus:
    return pb.WorldStatus(
        phase=s.phase,
        tick=s.tick,
        ticks=s.ticks,
        live=s.live,
        held_steps=s.held_steps,
        rejected=dict(s.rejected),
        reason=s.reason,
        seconds=s.seconds,
    )


def connectivity(link: r.Link) -> pb.Connectivity:
    c, travel = link.connectivity, link.travel
    computed = link.lambda2 == link.lambda2  # not NaN: λ2 known as of lambda2_tick
    return pb.Connectivity(
        tick=c.tick,
        links=c.links,
        components=c.components,
        lambda2=link.lambda2 if computed else 0.0,
        lambda2_tick=link.lambda2_tick if computed else -1,
        breaks=len(c.broken),
        broken_links=c.broken.ravel().tolist(),
        held=link.held,
        held_steps=link.held_steps,
        rejected=link.rejected,
        violations=link.violations,
        unaudited=link.unaudited,
        leader_path=travel.get("leader_path", 0.0),
        centroid_path=travel.get("centroid_path", 0.0),
        leader_lag=travel.get("leader_lag", 0.0),
        over_eq3=link.over_eq3,
    )
