"""`tether inspect` on several logs of one run (the segments of a restarted monitor, the log a
world resumed from and the log of the resumed world): the run as a whole, which ticks some log
recorded and which none did (the gaps)."""

from __future__ import annotations

from pathlib import Path

from tether.monitor.analysis import inspect
from tether.monitor.analysis.logfile import LogError

SAME = ("run", "scenario", "seed", "robots", "dim", "ticks_planned")


def read(paths: list[Path]) -> dict:
    """The run of `paths` as a whole; LogError if a file is corrupt or of another run."""
    parts = [inspect.read(path)[0] for path in paths]
    first = parts[0]
    for part in parts[1:]:
        if any(str(part[k]) != str(first[k]) for k in SAME):
            raise LogError(
                f"{part['file']} is a log of run {part['run']} ({part['scenario']}, seed {part['seed']}), "
                f"{first['file']} of run {first['run']} ({first['scenario']}, seed {first['seed']}): not one run"
            )
    recorded = sorted((p for p in parts if p["first_tick"] is not None), key=lambda p: (p["first_tick"], p["ticks"]))
    gaps, end = [], -1
    for part in recorded:
        if part["first_tick"] > end + 1:
            gaps.append([end + 1, part["first_tick"] - 1])
        end = max(end, part["ticks"])
    planned = first["ticks_planned"]
    done = any(p["phase"] == "done" for p in parts)
    if not done and planned is not None and end < planned:
        gaps.append([end + 1, planned])  # the end of the run: no log saw it
    return {
        "run": first["run"],
        "scenario": first["scenario"],
        "seed": first["seed"],
        "robots": first["robots"],
        "ticks_planned": planned,
        "segments": [
            {
                k: p.get(k)
                for k in ("file", "first_tick", "ticks", "states", "phase", "cut_short", "resumed", "segment")
                if k in p
            }
            for p in recorded + [p for p in parts if p["first_tick"] is None]
        ],
        "last_tick": end if recorded else None,
        "gaps": gaps,
        "missing_ticks": sum(b - a + 1 for a, b in gaps),
        "phase": "done" if done else "incomplete",
        "whole": done and not gaps,
        "not_reproducible": inspect.not_reproducible(max((p["held_steps"] or 0 for p in parts), default=0)),
    }


def text(summary: dict) -> str:
    head = (
        f"run {summary['run']} ({summary['scenario']}, seed {summary['seed']}, {summary['robots']} robots) "
        f"in {len(summary['segments'])} logs"
    )
    rows = [
        f"  {p['file']}: ticks {p['first_tick']}..{p['ticks']} ({p['states']} states), {p['phase']}"
        + (", CUT SHORT" if p["cut_short"] else "")
        for p in summary["segments"]
    ]
    gaps = ", ".join(f"{a}..{b}" for a, b in summary["gaps"]) or "none"
    rows += [
        f"  {'last tick':<20} {summary['last_tick']} of {summary['ticks_planned']}",
        f"  {'gaps':<20} {gaps} ({summary['missing_ticks']} ticks no log recorded)",
        f"  {'phase':<20} {summary['phase']}",
        f"  {'whole':<20} {'yes' if summary['whole'] else 'no'}",
    ]
    if summary.get("not_reproducible"):
        rows.append(f"  NOT REPRODUCIBLE: {summary['not_reproducible']}")
    return "\n".join([head, *rows])
