"""`tether inspect`: one streaming pass over a log (through its index when it has one) that
gathers the run's summary and the series the figures need. Memory stays bounded: trajectories
keep at most about MAX_POINTS robot positions (every k-th tick), the rest are per-tick scalars."""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from monitor import runinfo, schemas
from monitor.logfile import Log, messages, open_log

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
    leader: int = -1
    dim: int = 2
    states: int = 0


def _stride(log: Log) -> int:
    run = log.metadata.get(runinfo.RUN, {})
    robots, ticks = int(run.get("robots") or 1), int(run.get("ticks") or 1)
    return max(1, math.ceil((ticks + 1) * robots / MAX_POINTS))


def read(path: str | Path) -> tuple[dict, Series]:
    log = open_log(path)
    series, stride = Series(), _stride(log)
    last_state, last_conn, violators, agents, final = None, None, Counter(), {}, None
    stats_topics = [t for t in log.channels if t.startswith("/agent/")]
    topics = [schemas.STATE_TOPIC, schemas.CONNECTIVITY_TOPIC, schemas.VIOLATIONS_TOPIC, "/world/status",
              *stats_topics]
    for topic, message in messages(log, topics):
        data = json.loads(message.data)
        if topic == schemas.STATE_TOPIC:
            last_state = data
            series.states += 1
            positions = np.asarray(data["positions"], dtype=float)
            series.dim, series.leader = positions.shape[1], data["leader"]
            if data["tick"] % stride == 0:
                series.frame_ticks.append(data["tick"])
                series.frames.append(positions)
            if data["leader"] >= 0:
                series.leader_path.append(positions[data["leader"]])
        elif topic == schemas.CONNECTIVITY_TOPIC:
            last_conn = data
            for name, value in (("ticks", data["tick"]), ("links", data["links"]),
                                ("components", data["components"]), ("breaks", len(data["broken_links"]))):
                getattr(series, name).append(value)
            if data.get("lambda2_tick", data["tick"]) == data["tick"]:  # λ2 computed on this tick
                series.lambda2_ticks.append(data["tick"])
                series.lambda2.append(data["lambda2"])
        elif topic == schemas.VIOLATIONS_TOPIC:
            violators[data["rid"]] += 1
        elif topic == "/world/status":
            final = data if data["phase"] in ("done", "aborted") else final
        else:
            agents[data["agent"]] = data
    if last_state is not None and (not series.frame_ticks or series.frame_ticks[-1] != last_state["tick"]):
        series.frame_ticks.append(last_state["tick"])
        series.frames.append(np.asarray(last_state["positions"], dtype=float))
    return summarize(log, series, last_state, last_conn, violators, agents, final), series


def summarize(log: Log, series: Series, state, conn, violators: Counter, agents: dict, final) -> dict:
    run = log.metadata.get(runinfo.RUN, {})
    size = log.path.stat().st_size
    states = series.states
    rejected = (conn or {}).get("rejected", 0) + sum(sum(a["rejected"].values()) for a in agents.values())
    return {
        "file": str(log.path), "bytes": size, "indexed": log.indexed, "cut_short": log.cut_short,
        "phase": final["phase"] if final else "incomplete",
        "run": run.get("run"), "scenario": run.get("scenario"), "robots": run.get("robots"), "dim": run.get("dim"),
        "bound": run.get("bound"), "seed": run.get("seed"), "ticks_planned": run.get("ticks"),
        "ticks": state["tick"] if state else None, "states": states,
        "links_first": series.links[0] if series.links else None,
        "links_last": series.links[-1] if series.links else None,
        "link_breaks": int(sum(series.breaks)),
        "disconnected_ticks": int(sum(c > 1 for c in series.components)),
        "max_components": max(series.components, default=0),
        "lambda2_min": min(series.lambda2, default=None),
        "violations": int(sum(violators.values())), "violators": dict(violators.most_common(20)),
        "unaudited": (conn or {}).get("unaudited"),
        "held_steps": state.get("held_steps") if state else None,
        "rejected_messages": rejected, "agents": len(agents),
        "bytes_per_tick": round(size / max(states, 1)),
        "channels": {t: {"messages": log.counts.get(t, 0), "encoding": c.message_encoding,
                         "schema": log.schemas.get(t, "")} for t, c in sorted(_grouped(log).items())},
        "metadata": sorted(log.metadata),
    }


def _grouped(log: Log) -> dict:
    """Channels, with the per-robot and per-agent mirrors folded into one pattern each."""
    out: dict = {}
    for topic, channel in log.channels.items():
        parts = topic.split("/")
        if len(parts) == 4 and parts[1] in ("robot", "agent"):
            key = f"/{parts[1]}/*/{parts[3]}"
            folded = out.get(key)
            log.counts[key] = log.counts.get(key, 0) + log.counts.get(topic, 0)
            log.schemas[key] = log.schemas.get(topic, "")
            out[key] = folded or channel
        else:
            out[topic] = channel
    return out


LINES = [("robots", "robots"), ("dim", "dimension"), ("bound", "bound mode"), ("ticks", "last tick"),
         ("states", "states recorded"), ("links_first", "links first"), ("links_last", "links last"),
         ("link_breaks", "link breaks"), ("disconnected_ticks", "disconnected ticks"),
         ("violations", "violations"), ("unaudited", "unaudited"), ("held_steps", "held steps"),
         ("rejected_messages", "rejected messages"), ("agents", "agents reported"), ("phase", "phase"),
         ("bytes", "bytes"), ("bytes_per_tick", "bytes per tick")]


def text(summary: dict) -> str:
    head = f"{summary['file']}: run {summary['run']} ({summary['scenario']}, seed {summary['seed']})"
    if summary["cut_short"]:
        head += f"\n  CUT SHORT: the log has no MCAP summary (its recorder did not close it); read up to tick " \
                f"{summary['ticks']} of {summary['ticks_planned']}"
    rows = [f"  {label:<20} {summary[key]}" for key, label in LINES]
    if summary["violators"]:
        rows.append("  violators            " + ", ".join(f"{r} ({n})" for r, n in summary["violators"].items()))
    rows.append("  channels:")
    rows += [f"    {t:<24} {c['messages']:>8}  {c['encoding']}  {c['schema']}" for t, c in summary["channels"].items()]
    return "\n".join([head, *rows])
