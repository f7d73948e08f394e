"""The MCAP log: JSON channels with jsonschema schemas, zstd chunks, flushed periodically so a
killed monitor loses at most about `flush_every` seconds of log."""

from __future__ import annotations

import json
import time
from pathlib import Path

from mcap.writer import CompressionType, Writer

from tether import __version__


class Recorder:
    def __init__(self, path: str | Path, flush_every: float = 0.5):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.stream = open(self.path, "wb")
        self.writer = Writer(self.stream, compression=CompressionType.ZSTD)
        self.writer.start(profile="", library=f"tether {__version__}")
        self.channels: dict[str, int] = {}
        self.flush_every, self.flushed = flush_every, time.monotonic()
        self.sequence = 0

    def channel(self, topic: str, schema: dict) -> int:
        if topic not in self.channels:
            schema_id = self.writer.register_schema(schema["title"], "jsonschema", json.dumps(schema).encode())
            self.channels[topic] = self.writer.register_channel(topic, "json", schema_id)
        return self.channels[topic]

    def write(self, topic: str, schema: dict, data: bytes, log_time: int | None = None) -> None:
        log_time = time.time_ns() if log_time is None else log_time
        self.sequence += 1
        self.writer.add_message(self.channel(topic, schema), log_time, data, log_time, self.sequence)
        if time.monotonic() - self.flushed > self.flush_every:
            self.flush()

    def metadata(self, name: str, data: dict) -> None:
        self.writer.add_metadata(name, {k: v if isinstance(v, str) else json.dumps(v) for k, v in data.items()})

    def flush(self) -> None:
        self.writer.flush()
        self.flushed = time.monotonic()

    def close(self) -> None:
        if self.stream.closed:
            return
        self.writer.finish()
        self.stream.close()
