"""Reading a tether MCAP log back, whole or cut short. A log closed cleanly has a summary (the
MCAP index): messages are streamed chunk by chunk through it. A log whose monitor was killed has
none: it is read as a stream up to the last complete chunk, and marked `cut_short`."""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from tether.errors import TetherError

READ_ERRORS = (McapError, EOFError, ValueError, KeyError, OSError, IndexError, struct.error)


class LogError(TetherError):
    """A file that is not a readable MCAP log."""


@dataclass
class Log:
    path: Path
    indexed: bool
    cut_short: bool = False
    metadata: dict[str, dict] = field(default_factory=dict)
    channels: dict[str, Channel] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    schemas: dict[str, str] = field(default_factory=dict)


def _metadata(records) -> dict[str, dict]:
    found = {}
    for record in records:
        found[record.name] = {k: _value(v) for k, v in record.metadata.items()}
    return found


def _value(text: str):
    try:
        return json.loads(text)
    except ValueError:
        return text


def open_log(path: str | Path) -> Log:
    """The log's metadata and channels; whether it has its index or was cut short."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"no such file: {path}")
    with open(path, "rb") as f:
        try:
            reader = make_reader(f)
        except READ_ERRORS as exc:
            raise LogError(f"{path} is not an MCAP file: {exc}") from None
        try:
            summary = reader.get_summary()
        except READ_ERRORS:
            summary = None
        if summary is not None and summary.chunk_indexes:
            log = Log(path, indexed=True, metadata=_metadata(reader.iter_metadata()))
            for channel in summary.channels.values():
                log.channels[channel.topic] = channel
                log.schemas[channel.topic] = summary.schemas[channel.schema_id].name if channel.schema_id else ""
            stats = summary.statistics
            for cid, n in (stats.channel_message_counts.items() if stats else ()):
                log.counts[summary.channels[cid].topic] = n
            return log
    return _scan(path)


def _scan(path: Path) -> Log:
    """No index: one streaming pass for metadata, channels and counts; cut short unless a footer ends it."""
    log = Log(path, indexed=False, cut_short=True)
    schemas, by_id = {}, {}
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Message):
                    topic = by_id[record.channel_id].topic
                    log.counts[topic] = log.counts.get(topic, 0) + 1
                elif isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    by_id[record.id] = record
                    log.channels[record.topic] = record
                    log.schemas[record.topic] = schemas.get(record.schema_id, "")
                elif isinstance(record, Metadata):
                    log.metadata[record.name] = {k: _value(v) for k, v in record.metadata.items()}
                elif isinstance(record, Footer):
                    log.cut_short = False
        except READ_ERRORS:
            log.cut_short = True
    return log


def messages(log: Log, topics: list[str]) -> Iterator[tuple[str, Message]]:
    """(topic, message) of `topics` in the order they were written (a stream, never all in memory);
    stops quietly at a cut-short end."""
    wanted = set(topics)
    with open(log.path, "rb") as f:
        reader = make_reader(f) if log.indexed else NonSeekingReader(f)
        try:
            for _, channel, message in reader.iter_messages(topics=list(wanted), log_time_order=False):
                yield channel.topic, message
        except READ_ERRORS:
            log.cut_short = True
