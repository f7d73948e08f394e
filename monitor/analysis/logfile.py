"""Reading a tether MCAP log back, verified as it is read: the magic at both ends, every record's
structure, every chunk's CRC and, for a log closed cleanly, the data section's CRC and the
summary's message counts. A log whose monitor was killed has no summary: it is read up to its last
complete record and marked `cut_short`. Anything else wrong with a file is a LogError."""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import zstandard
from mcap.exceptions import McapError
from mcap.records import Channel, DataEnd, Footer, Message, Metadata, Schema, Statistics
from mcap.stream_reader import CRCValidationError, StreamReader

from tether.errors import TetherError

MAGIC = b"\x89MCAP0\r\n"


class LogError(TetherError):
    """A file that is not a readable, intact MCAP log."""


@dataclass
class Log:
    """What one pass over a log found: its metadata and channels (by topic), the messages per
    topic, whether it ended with its summary (`indexed`) or was cut short, and where it ends."""

    path: Path
    indexed: bool = False
    cut_short: bool = False
    metadata: dict[str, dict] = field(default_factory=dict)
    channels: dict[str, Channel] = field(default_factory=dict)
    schemas: dict[str, str] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    statistics: Statistics | None = None


def _value(text: str):
    try:
        return json.loads(text)
    except ValueError:
        return text


def _ends(path: Path) -> bool:
    """Whether the file ends with the MCAP magic (a log closed cleanly does); LogError if it does
    not start with it."""
    size = path.stat().st_size
    with open(path, "rb") as f:
        head = f.read(len(MAGIC))
        if head != MAGIC:
            raise LogError(f"{path} is not an MCAP file (it does not start with the MCAP magic)")
        if size < 2 * len(MAGIC):
            return False
        f.seek(size - len(MAGIC))
        return f.read(len(MAGIC)) == MAGIC


def records(path: str | Path, topics: set[str] | None = None, log: Log | None = None) -> Iterator[tuple[str, Message]]:
    """(topic, message) of `topics` (all if None) in the order they were written, verified as they
    are read; fills `log` as it goes. Raises LogError for a corrupt file."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"no such file: {path}")
    whole = _ends(path)
    log = log if log is not None else Log(path)
    by_id: dict[int, str] = {}
    schemas: dict[int, str] = {}
    ended = False
    with open(path, "rb") as f:
        reader = StreamReader(f, validate_crcs=True)
        try:
            for record in reader.records:
                if isinstance(record, Message):
                    topic = by_id.get(record.channel_id)
                    if topic is None:
                        raise LogError(f"{path} is corrupt: a message on channel {record.channel_id}, never declared")
                    log.counts[topic] = log.counts.get(topic, 0) + 1
                    if topics is None or topic in topics:
                        yield topic, record
                elif isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    by_id[record.id] = record.topic
                    log.channels[record.topic] = record
                    log.schemas[record.topic] = schemas.get(record.schema_id, "")
                elif isinstance(record, Metadata):
                    log.metadata[record.name] = {k: _value(v) for k, v in record.metadata.items()}
                elif isinstance(record, Statistics):
                    log.statistics = record
                elif isinstance(record, DataEnd):
                    ended = True
                elif isinstance(record, Footer):
                    log.indexed = True
        except LogError:
            raise
        except (CRCValidationError, zstandard.ZstdError) as exc:  # a record that is all there, and wrong
            raise LogError(f"{path} is corrupt: {exc}") from None
        except (McapError, ValueError, EOFError, KeyError, OSError, struct.error) as exc:
            if whole:
                raise LogError(f"{path} is corrupt: {exc}") from None
            log.cut_short = True  # whole up to where it ends: its recorder was stopped mid-record
            return
    if not log.indexed:
        log.cut_short = True
        return
    if not ended:
        raise LogError(f"{path} is corrupt: its summary comes without the end of its data section")
    expected = {} if log.statistics is None else log.statistics.channel_message_counts
    found = {cid: log.counts.get(topic, 0) for cid, topic in by_id.items()}
    if {k: v for k, v in expected.items() if v} != {k: v for k, v in found.items() if v}:
        raise LogError(
            f"{path} is corrupt: its summary counts {sum(expected.values())} messages, "
            f"the file holds {sum(found.values())}"
        )


def open_log(path: str | Path) -> Log:
    """One verified pass over the whole log: its metadata, channels and message counts."""
    log = Log(Path(path))
    for _ in records(path, set(), log):
        pass
    return log
