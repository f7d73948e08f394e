"""`tether inspect`: one streaming pass over a log (through its index when it has one) that
gathers the run's summary and the series the figures need. Memory stays bounded: trajectories
keep at most about MAX_POINTS robot positions (every k-th tick), the rest are per-tick scalars."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from tether import laws
from tether.monitor.analysis import segments
from tether.monitor.analysis.logfile import Log, records
from tether.monitor.log import robots, runinfo, world
from tether.monitor.log import tether_pb2 as pb

MAX_POINTS = 4_000_000


@dataclass
class Series:
    """Per-tick curves and a thinned trajectory record."""

    ticks: list = field(default_factory=list)
    links: list = field(default_factory=list)
    lambda2: list = field(default_factory=list)
    lambda2_ticks: list = field(default_factory=list)
    components: list = field(default_factory=list)
    breaks: list = field(default_factory=list)
    frame_ticks: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    leader_path: list = field(default_factory=list)
    lag: list = field(default_factory=list)
    members: list = field(default_factory=list)  # robots in the group, per state (§VII)
    member_ticks: list = field(default_factory=list)  # the tick of each of those states
    groups: list = field(default_factory=list)  # the world's decisions on joins and leaves
    leader: int = -1
    first_tick: int | None = None
    dim: int = 2
    states: int = 0


def _stride(log: Log) -> int:
    run = log.metadata.get(runinfo.RUN, {})
    robots, ticks = int(run.get("robots") or 1), int(run.get("ticks") or 1)
    return max(1, math.ceil((ticks + 1) * robots / MAX_POINTS))


TOPICS = {world.STATE, world.CONNECTIVITY, world.STATUS, world.GROUP, robots.VIOLATIONS, robots.STATS}


def read(path: str | Path) -> tuple[dict, Series]:
    """One verified pass over a log: its summary and the series the figures need."""
    log, series, stride = Log(Path(path)), Series(), 0
    last_state, last_conn, agents, final = None, None, {}, None
    violators: Counter[str] = Counter()
    for topic, message in records(path, TOPICS, log):
        if topic == world.STATE:
            state = pb.WorldState.FromString(message.data)
            positions = world.positions(state)
            stride = stride or _stride(log)
            last_state = (state, positions)
            series.states += 1
            series.dim, series.leader = positions.shape[1], state.leader
            series.members.append(len(positions) - len(set(state.departed)))
            series.member_ticks.append(state.tick)
            if series.first_tick is None:
                series.first_tick = state.tick
            if state.departed:  # a robot that left the group is drawn no more (§VII)
                positions = positions.copy()
                positions[list(state.departed)] = float("nan")
                last_state = (state, positions)
            if state.tick % stride == 0:
                series.frame_ticks.append(state.tick)
                series.frames.append(positions)
            if state.leader >= 0:
                series.leader_path.append(positions[state.leader])
        elif topic == world.CONNECTIVITY:
            conn = last_conn = pb.Connectivity.FromString(message.data)
            series.ticks.append(conn.tick)
            series.links.append(conn.links)
            series.components.append(conn.components)
            series.breaks.append(conn.breaks)
            series.lag.append(conn.leader_lag)
            if conn.lambda2_tick == conn.tick:  # λ2 computed on this tick
                series.lambda2_ticks.append(conn.tick)
                series.lambda2.append(conn.lambda2)
        elif topic == world.GROUP:
            series.groups.append(pb.GroupChange.FromString(message.data))
        elif topic == robots.VIOLATIONS:
            violators[pb.Violation.FromString(message.data).rid] += 1
        elif topic == world.STATUS:
            status = pb.WorldStatus.FromString(message.data)
            final = status if status.phase in ("done", "aborted") else final
        else:
            stats = pb.AgentStats.FromString(message.data)
            agents[stats.agent] = stats
    if last_state is not None and (not series.frame_ticks or series.frame_ticks[-1] != last_state[0].tick):
        series.frame_ticks.append(last_state[0].tick)
        series.frames.append(last_state[1])
    summary = summarize(log, series, last_state[0] if last_state else None, last_conn, violators, agents, final)
    after = segments.successor(log.path, segments.Head(log.path, log.metadata))
    if after is not None:
        summary["continued_by"] = {
            "file": after.path.name,
            "first_tick": after.first_tick,
            "gap": segments.gap(after.segment, after.first_tick),
        }
    summary["not_whole"] = not_whole(summary)
    summary["not_reproducible"] = not_reproducible(summary.get("held_steps"))
    return summary, series


def not_whole(summary: dict) -> list[str]:
    """Why one log does not hold its run whole, in words ([]: it does, from tick 0 or from the
    tick its world resumed the run at, to the run's end): cut short, not finished, a monitor that
    started late, a segment of a restarted monitor's chain read alone."""
    why = []
    first, resumed, segment = summary.get("first_tick"), summary.get("resumed") or {}, summary.get("segment") or {}
    if first is None:
        why.append("it holds no tick of the run")
    elif first and not (resumed and first == int(resumed["tick"])):
        if segment:
            gap = segment.get("gap") or []
            lost = f", and ticks {gap[0]}..{gap[1]} are in no log" if gap else ""
            why.append(
                f"it is segment {segment['index']} of the run's log: it holds the run from tick {first} on, the "
                f"ticks before are in {segment['previous']}{lost} (give every segment: tether inspect "
                f"{segment.get('first') or segment['previous']} ... {Path(summary['file']).name})"
            )
        else:
            why.append(
                f"its monitor started late: it holds the run from tick {first} on, ticks 0..{first - 1} are in no log"
            )
    if summary.get("cut_short"):
        why.append("it is cut short (its recorder did not close it)")
    elif summary.get("phase") != "done":
        why.append(
            "the run did not finish in it" + (" (it goes on in the next segment)" if "continued_by" in summary else "")
        )
    return why


def not_reproducible(held_steps: int | None) -> str | None:
    """Why the run's trajectory is not its seed's, in words (None: it is, as far as the world's
    tick semantics go): a robot held still for a tick because its command came after the deadline
    or it had no controller moves otherwise than the same run in one process (`tether sim`)."""
    if not held_steps:
        return None
    return (
        f"{held_steps} steps were held (a command later than the --deadline, or a robot with no "
        "controller): the trajectory is not the seed's; --deadline none makes a run wait for every command"
    )


def summarize(log: Log, series: Series, state, conn, violators: Counter, agents: dict, final) -> dict:
    run = log.metadata.get(runinfo.RUN, {})
    size = log.path.stat().st_size
    states, first = series.states, series.first_tick
    rejected = (conn.rejected if conn else 0) + sum(sum(a.rejected.values()) for a in agents.values())
    return {
        "file": str(log.path),
        "bytes": size,
        "indexed": log.indexed,
        "cut_short": log.cut_short,
        "phase": final.phase if final else "incomplete",
        "run": run.get("run"),
        "scenario": run.get("scenario"),
        "robots": run.get("robots"),
        "dim": run.get("dim"),
        "bound": run.get("bound"),
        "law": _law(run.get("law") or {}, run.get("bound")),
        "seed": run.get("seed"),
        "ticks_planned": run.get("ticks"),
        "first_tick": series.first_tick,
        "ticks": state.tick if state else None,
        "states": states,
        "links_first": series.links[0] if series.links else None,
        "links_last": series.links[-1] if series.links else None,
        "link_breaks": int(sum(series.breaks)),
        "disconnected_ticks": int(sum(c > 1 for c in series.components)),
        "max_components": max(series.components, default=0),
        "lambda2_min": min(series.lambda2, default=None),
        "leader_path": round(conn.leader_path, 3) if conn else None,
        "centroid_path": round(conn.centroid_path, 3) if conn else None,
        "max_leader_lag": round(max(series.lag), 3) if series.lag else None,
        "violations": int(sum(violators.values())),
        **({"over_eq3": conn.over_eq3 if conn else 0} if not _own(run) else {}),
        "violators": dict(violators.most_common(20)),
        "unaudited": conn.unaudited if conn else None,
        "held_steps": state.held_steps if state else None,
        "rejected_messages": rejected,
        "agents": len(agents),
        **group_summary(series),
        "bytes_per_tick": round(size / max(states, 1)),
        "channels": {
            t: {"messages": log.counts.get(t, 0), "encoding": c.message_encoding, "schema": log.schemas.get(t, "")}
            for t, c in sorted(log.channels.items())
        },
        "metadata": sorted(log.metadata),
        **({"resumed": log.metadata[runinfo.RESUME]} if runinfo.RESUME in log.metadata else {}),
        **(
            {"segment": {**log.metadata[runinfo.SEGMENT], "gap": segments.gap(log.metadata[runinfo.SEGMENT], first)}}
            if runinfo.SEGMENT in log.metadata
            else {}
        ),
    }


def _own(run: dict) -> bool:
    """Whether the run's law is one of tether's own (audited against its bound; older logs name none)."""
    return (run.get("law") or {}).get("name", run.get("bound")) in laws.OWN


def _law(law: dict, bound: str | None) -> str:
    """The law that steered the run, as `tether inspect` prints it: name, version, its parameters."""
    if not law:
        return str(bound)
    params = ", ".join(f"{k}={v}" for k, v in sorted(law.get("params", {}).items()))
    return f"{law.get('name')} {law.get('version')}" + (f" ({params})" if params else "")


def group_summary(series: Series) -> dict:
    """The open group (§VII): robots at the first and last state, joins and leaves applied,
    refusals by reason, each decision with its tick."""
    refused = Counter(g.reason for g in series.groups if not g.applied)
    return {
        "robots_start": series.members[0] if series.members else None,
        "robots_end": series.members[-1] if series.members else None,
        "joins": sum(g.applied and g.request == "join" for g in series.groups),
        "leaves": sum(g.applied and g.request == "leave" for g in series.groups),
        "refusals": dict(sorted(refused.items())),
        "group_changes": [
            {
                "tick": g.tick,
                "kind": g.request,
                "applied": g.applied,
                "robot": g.robot,
                **({"reason": g.reason, "detail": g.detail} if not g.applied else {}),
                "source": g.source,
            }
            for g in series.groups
        ],
    }


LINES = [
    ("robots", "robots"),
    ("dim", "dimension"),
    ("bound", "bound mode"),
    ("law", "law"),
    ("first_tick", "first tick"),
    ("ticks", "last tick"),
    ("states", "states recorded"),
    ("links_first", "links first"),
    ("links_last", "links last"),
    ("link_breaks", "link breaks"),
    ("disconnected_ticks", "disconnected ticks"),
    ("leader_path", "leader path"),
    ("centroid_path", "centroid path"),
    ("max_leader_lag", "max leader lag"),
    ("violations", "violations"),
    ("unaudited", "unaudited"),
    ("held_steps", "held steps"),
    ("rejected_messages", "rejected messages"),
    ("agents", "agents reported"),
    ("phase", "phase"),
    ("bytes", "bytes"),
    ("bytes_per_tick", "bytes per tick"),
]


def text(summary: dict) -> str:
    head = f"{summary['file']}: run {summary['run']} ({summary['scenario']}, seed {summary['seed']})"
    if summary["cut_short"]:
        head += (
            f"\n  CUT SHORT: the log has no MCAP summary (its recorder did not close it); read up to tick "
            f"{summary['ticks']} of {summary['ticks_planned']}"
        )
    rows = [*_place(summary), *(f"  NOT WHOLE: {why}" for why in summary.get("not_whole") or ())]
    if summary.get("not_reproducible"):
        rows.append(f"  NOT REPRODUCIBLE: {summary['not_reproducible']}")
    rows += [f"  {label:<20} {summary[key]}" for key, label in LINES]
    if "over_eq3" in summary:
        rows.append(f"  {'over eq. 3':<20} {summary['over_eq3']} (steps longer than eq. 3 allows; not violations)")
    if summary.get("group_changes"):
        rows.append(
            f"  {'robots start, end':<20} {summary['robots_start']}, {summary['robots_end']}: "
            f"{summary['joins']} joined, {summary['leaves']} left, refused "
            + (", ".join(f"{k} {v}" for k, v in summary["refusals"].items()) or "none")
        )
        rows += [
            f"    tick {g['tick']}: {g['kind']} of robot {g['robot']} "
            + ("applied" if g["applied"] else f"refused ({g['reason']}: {g['detail']})")
            for g in summary["group_changes"][:20]
        ]
    if summary["violators"]:
        rows.append("  violators            " + ", ".join(f"{r} ({n})" for r, n in summary["violators"].items()))
    rows.append("  channels:")
    rows += [f"    {t:<24} {c['messages']:>8}  {c['encoding']}  {c['schema']}" for t, c in summary["channels"].items()]
    return "\n".join([head, *rows])


def _place(summary: dict) -> list[str]:
    """Where this log stands in its run: a resumed world's, a segment after a gap, one continued."""
    rows = []
    if "resumed" in summary:
        rows.append(
            f"  RESUMED: the world took the run up at tick {summary['resumed']['tick']} from "
            f"{summary['resumed']['log']}"
        )
    if "segment" in summary:
        seg = summary["segment"]
        rows.append(
            f"  SEGMENT {seg['index']}: continues {seg['previous']} (which ends at tick "
            f"{seg['previous_last_tick']}) from tick {summary['first_tick']}: {segments.missing(seg['gap'])}"
        )
    if "continued_by" in summary:
        after = summary["continued_by"]
        rows.append(f"  CONTINUED by {after['file']} from tick {after['first_tick']}: {segments.missing(after['gap'])}")
    return rows


def targets(path: str | Path) -> list[list]:
    """The targets a run's world applied, as a scenario's `leader.targets` ([tick, [x, y(, z)]], ...):
    what `tether run --replay-targets` sets again at the same ticks (of several at one tick, the
    world applied them in order, so the last is the one in force)."""
    applied: dict[int, list[float]] = {}
    for _, message in records(path, {world.TARGET}):
        change = pb.TargetChange.FromString(message.data)
        if change.accepted:
            applied[change.tick] = list(change.target)
    return [[tick, target] for tick, target in sorted(applied.items())]
