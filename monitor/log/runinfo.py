"""The log's metadata records: what run this is (scenario, parameters, seed, the world serving it),
what recorded it (versions) and how (record options); where a resumed world took the run up
(`resume`) and which earlier log of the run this one continues (`segment`). Written first, so a
log cut short still has them; the monitor adds a `summary` record when it closes the log cleanly."""

from __future__ import annotations

import platform
from importlib import metadata as packages

from tether import __version__
from tether.wire import VERSION, RunInfo

RUN, SCENARIO, PARAMS, VERSIONS, RECORDING, SUMMARY = "run", "scenario", "params", "versions", "recording", "summary"
RESUME, SEGMENT = "resume", "segment"
PACKAGES = ("eclipse-zenoh", "numpy", "scipy", "msgpack", "foxglove-sdk", "protobuf")


def versions() -> dict:
    found = {"tether": __version__, "wire": str(VERSION), "python": platform.python_version()}
    for name in PACKAGES:
        try:
            found[name] = packages.version(name)
        except packages.PackageNotFoundError:
            found[name] = "absent"
    return found


def metadata(info: RunInfo, recording: dict, segment: dict | None = None) -> dict[str, dict]:
    """The records a log starts with; `segment`: the earlier log of the run this one continues
    ({"index", "previous", "previous_last_tick", "first"})."""
    extra = {RESUME: dict(info.resumed)} if info.resumed else {}
    if segment:
        extra[SEGMENT] = dict(segment)
    return {
        RUN: {
            "run": info.run,
            "seed": info.seed,
            "robots": info.robots,
            "dim": info.dim,
            "ticks": info.ticks,
            "scenario": info.scenario.get("name", ""),
            "bound": info.params.get("bound", ""),
            "law": dict(info.law),
            "world": info.world,
        },
        SCENARIO: info.scenario,
        PARAMS: info.params,
        VERSIONS: versions(),
        RECORDING: recording,
        **extra,
    }
