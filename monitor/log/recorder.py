"""The MCAP log, written by foxglove-sdk's writer: zstd chunks, flushed every `flush_every`
seconds, so a killed monitor loses at most about that much of the log: a reader of the cut file
gets every chunk written before the kill, and the file ends cleanly after the last of them (the
chunk in progress is kept in memory, `disable_seeking`, never written with a placeholder length).
With a live view, the same records go to its viewers too (`tether.monitor.log.live`)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import foxglove
from foxglove.mcap import MCAPCompression, MCAPWriteOptions

from tether.monitor.log import records as r
from tether.monitor.log.channels import TOPICS, Channels, Sink
from tether.monitor.log.live import LiveView
from tether.monitor.log.scene import Scene

CHUNK_SIZE = 1 << 20
ZSTD_LEVEL = 1  # zstd's fastest level: the log is written while the run goes on


def write_options() -> MCAPWriteOptions:
    """The log's MCAP writer: zstd chunks of CHUNK_SIZE, no seeking index (written as the run goes)."""
    return MCAPWriteOptions(
        compression=MCAPCompression.Zstd,
        compression_level=ZSTD_LEVEL,
        chunk_size=CHUNK_SIZE,
        compression_threads=0,
        profile="",
        disable_seeking=True,
    )


class Recorder:
    """The log of one run: the MCAP file (every topic, on a context of its own) and, if one is
    served, the live view, both fed by one set of channels."""

    def __init__(self, path: str | Path, scene: Scene, flush_every: float = 0.5, live: LiveView | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.context = context = foxglove.Context()  # kept: a context that is dropped closes its channels
        self.writer = foxglove.open_mcap(
            self.path, allow_overwrite=True, context=context, writer_options=write_options()
        )
        sinks = [Sink(context, frozenset(TOPICS))] + ([] if live is None else [live.sink])
        self.channels, self.live = Channels(scene, sinks), live
        self.flush_every, self.flushed = flush_every, time.monotonic()
        self.messages = 0
        self.closed = False

    def write(self, entries: list[r.Entry]) -> None:
        if self.live is not None and self.live.joined():  # first: a viewer that subscribed sees the
            self.channels.resend_frame(1)  # whole scene at once, then this write's changes to it
        self.channels.write(entries)
        self.messages += len(entries)
        if time.monotonic() - self.flushed > self.flush_every:
            self.flush()

    def metadata(self, name: str, data: dict) -> None:
        self.writer.write_metadata(name, {k: v if isinstance(v, str) else json.dumps(v) for k, v in data.items()})

    def flush(self) -> None:
        """Close the chunk in progress and hand it to the OS: it survives a SIGKILL from now on."""
        self.writer.flush()
        self.flushed = time.monotonic()

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self.writer.close()
            self.channels.close()
