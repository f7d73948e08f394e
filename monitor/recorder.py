"""The MCAP log: JSON channels with jsonschema schemas and the per-robot mirror's protobuf
channels (one schema record per title), zstd chunks, flushed every `flush_every` seconds, so a
killed monitor loses at most about that much of the log: a reader of the cut file gets every
chunk written before the kill."""

from __future__ import annotations

import json
import time
from pathlib import Path

from mcap.writer import CompressionType

from monitor import proto
from monitor.mcapfast import FastWriter
from tether import __version__

PROFILE = ""
ENCODING, SCHEMA_ENCODING = "json", "jsonschema"
CHUNK_SIZE = 1 << 20
ZSTD_LEVEL = 1  # faster than the library's 3, for a chunk about 1 % larger (micro.json's `zstd`)


class Recorder:
    def __init__(self, path: str | Path, flush_every: float = 0.5):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.stream = open(self.path, "wb")
        self.writer = FastWriter(self.stream, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD,
                                 level=ZSTD_LEVEL)
        self.writer.start(profile=PROFILE, library=f"tether {__version__}")
        self.schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}
        self.flush_every, self.flushed = flush_every, time.monotonic()
        self.sequence = 0
        self.messages = 0

    def channel(self, topic: str, schema: dict) -> int:
        """A JSON channel with a jsonschema schema, or a protobuf one (monitor.proto.schema)."""
        if topic not in self.channels:
            title = schema["title"]
            binary = schema.get("encoding") == proto.ENCODING
            if title not in self.schemas:
                self.schemas[title] = self.writer.register_schema(
                    title, proto.ENCODING if binary else SCHEMA_ENCODING,
                    schema["data"] if binary else json.dumps(schema).encode())
            self.channels[topic] = self.writer.register_channel(topic, proto.ENCODING if binary else ENCODING,
                                                                self.schemas[title])
        return self.channels[topic]

    def write(self, topic: str, schema: dict, data: bytes, log_time: int | None = None) -> None:
        self.write_many([(topic, schema, data, log_time)])

    def write_many(self, records) -> None:
        """`write` each (topic, schema, data, log time ns) in order, in one call."""
        messages, channels, sequence = [], self.channels, self.sequence
        for topic, schema, data, log_time in records:
            channel = channels.get(topic)
            if channel is None:
                channel = self.channel(topic, schema)
            if log_time is None:
                log_time = time.time_ns()
            sequence += 1
            messages.append((channel, log_time, data, log_time, sequence))
        self.writer.add_messages(messages)
        self.messages += sequence - self.sequence
        self.sequence = sequence
        self.maybe_flush()

    def metadata(self, name: str, data: dict) -> None:
        self.writer.add_metadata(name, {k: v if isinstance(v, str) else json.dumps(v) for k, v in data.items()})

    def maybe_flush(self) -> None:
        if time.monotonic() - self.flushed > self.flush_every:
            self.flush()

    def flush(self) -> None:
        """Close the chunk in progress and hand it to the OS: it survives a SIGKILL from now on."""
        self.writer.flush()
        self.flushed = time.monotonic()

    def close(self) -> None:
        if self.stream.closed:
            return
        self.writer.finish()
        self.stream.close()
