"""/monitor/events as Foxglove's foxglove.Log, for a Log panel."""

from __future__ import annotations

from foxglove.messages import Log, LogLevel, Timestamp

from tether.monitor.log import records as r

EVENTS = "/monitor/events"
LEVELS = {r.DEBUG: LogLevel.Debug, r.INFO: LogLevel.Info, r.WARNING: LogLevel.Warning, r.ERROR: LogLevel.Error}


def event(ns: int, e: r.Event) -> Log:
    return Log(
        timestamp=Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000),
        level=LEVELS[e.level],
        message=e.message,
        name=e.name,
        file="",
        line=0,
    )
