"""A run's log in segments. A monitor restarted while its run goes on neither overwrites the log of
the monitor before it nor needs another command line: it writes the next file of the chain
x.mcap, x.1.mcap, x.2.mcap, ..., whose `segment` metadata names the file it continues and that
file's last tick. The ticks between are the gap, stated in the new log (metadata, an event, the
summary) and by `tether inspect` on either file or on the chain."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from tether.monitor.analysis.logfile import MAGIC, Log, LogError, records
from tether.monitor.log import runinfo, world
from tether.monitor.log import tether_pb2 as pb
from tether.wire import RunInfo

SAME = ("run", "seed", "robots", "dim", "ticks", "scenario")  # what makes two logs logs of one run


@dataclass
class Head:
    """What one pass over a log tells of its place in a run: its metadata, the first and last
    tick it recorded, and whether the run ended in it (a final status `done`)."""

    path: Path
    metadata: dict = field(default_factory=dict)
    first_tick: int | None = None
    last_tick: int | None = None
    finished: bool = False

    @property
    def run(self) -> dict:
        return self.metadata.get(runinfo.RUN) or {}

    @property
    def segment(self) -> dict:
        return self.metadata.get(runinfo.SEGMENT) or {}

    @property
    def index(self) -> int:
        return int(self.segment.get("index", 0))


def path_of(out: Path, index: int) -> Path:
    """Segment `index` of the chain of `out` (0: `out` itself)."""
    return out if index == 0 else out.with_name(f"{out.stem}.{index}{out.suffix}")


def latest(out: Path) -> int | None:
    """The index of the last existing segment of `out`'s chain (None: not even `out`)."""
    pattern = re.compile(rf"{re.escape(out.stem)}\.([1-9][0-9]*){re.escape(out.suffix)}")
    found = [int(m.group(1)) for p in out.parent.glob(f"{out.stem}.*{out.suffix}") if (m := pattern.fullmatch(p.name))]
    return max(found) if found else (0 if out.exists() else None)


def look(path: Path, whole: bool = True) -> Head:
    """The head of the log at `path`: metadata and first tick, and with `whole` its last tick and
    whether it finished (a pass over every state)."""
    head, log = Head(path), Log(path)
    for topic, message in records(path, {world.STATE, world.STATUS}, log):
        if topic == world.STATE:
            tick = pb.WorldState.FromString(message.data).tick
            head.first_tick = tick if head.first_tick is None else head.first_tick
            head.last_tick = tick
            if not whole:
                break
        elif pb.WorldStatus.FromString(message.data).phase == "done":
            head.finished = True
    head.metadata = log.metadata
    return head


def same(a: dict, b: dict) -> bool:
    """Whether two `run` metadata records are of one run."""
    return all(str(a.get(k)) == str(b.get(k)) for k in SAME)


def previous(out: Path, info: RunInfo) -> Head | None:
    """The last segment of `out`'s chain if this monitor continues it: a log of this run (same
    name, seed, size, ticks, scenario) that did not see the run end, written while the world now
    serving it served it, or before this world resumed the run (a log without a world id counts
    as either). None: `out` is written afresh (no log there, an empty one, or one of another or a
    finished run, replaced as before). LogError: a file there that is not a readable log."""
    index = latest(out)
    if index is None:
        return None
    path = path_of(out, index)
    if path.stat().st_size <= len(MAGIC):  # a monitor killed before it wrote anything
        return None
    try:
        head = look(path)
    except LogError as exc:
        raise LogError(f"{exc}; it is not overwritten: give another --out, or move it away") from None
    mine = runinfo.metadata(info, {})[runinfo.RUN]
    world_id = str(head.run.get("world") or "")
    if not same(head.run, mine) or head.finished or head.last_tick is None:
        return None
    if world_id and world_id != info.world and not info.resumed:
        return None
    return head


def gap(segment: dict, first_tick: int | None) -> list[int]:
    """[first, last] ticks no monitor recorded between the previous segment and this one ([]: none)."""
    if not segment or first_tick is None:
        return []
    last = int(segment["previous_last_tick"])
    return [last + 1, first_tick - 1] if first_tick > last + 1 else []


def missing(gap: list[int]) -> str:
    """A `gap` in words: the ticks not recorded, or none."""
    return f"ticks {gap[0]}..{gap[1]} were not recorded" if gap else "no tick missing"


def successor(path: Path, head: Head) -> Head | None:
    """The next segment of the chain `path` belongs to, if one continues it."""
    base = path if not head.segment else path.with_name(str(head.segment.get("first") or path.name))
    following = path_of(base, head.index + 1)
    if not following.is_file():
        return None
    try:
        nxt = look(following, whole=False)
    except LogError:
        return None
    return nxt if nxt.segment.get("previous") == path.name and same(nxt.run, head.run) else None


def unseen(first_tick: int | None, resumed: dict, segment: dict) -> str | None:
    """Why a log that starts after tick 0 does not hold its run from where its recording could
    begin, or None: it starts where its world resumed the run, or continues its previous segment
    with no tick missing."""
    if not first_tick or (resumed and first_tick == int(resumed["tick"])):
        return None
    if not segment:
        return "the ticks before were not seen"
    unrecorded = gap(segment, first_tick)
    if not unrecorded:
        return None
    return f"it continues {segment['previous']}, which ends at tick {segment['previous_last_tick']}: " + missing(
        unrecorded
    )
