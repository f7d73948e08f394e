"""mcap's Writer with a cheaper `add_message`, and `add_messages` for a batch in one loop: one
struct.pack and two buffer writes per message, where the library builds a Message record and
makes seven; and each chunk's message indexes
packed at once, where the library makes two writes per message. It keeps the Writer's own
bookkeeping (statistics, the chunk's message index and time range), so the file is byte for byte
what `Writer.add_message` writes (tests/monitor/test_mcapfast.py checks that). With `level`, zstd
chunks are compressed at that level instead of the library's 3 (`zstd` in bench/results/micro.json
measures level 1 against 3). It reaches into mcap 1.x's private state, which pyproject.toml pins: a
changed library fails that test."""

from __future__ import annotations

import itertools
import struct

import mcap.writer
import zstandard
from mcap.opcode import Opcode
from mcap.records import MessageIndex
from mcap.writer import Writer

HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel id, sequence, log time, publish time
FIXED = 2 + 4 + 8 + 8  # the record's bytes before the message data
INDEX = struct.Struct("<BQHI")  # opcode, record length, channel id, byte length of the (time, offset) pairs


class FastIndex(MessageIndex):
    """A chunk's index of one channel, (log time, offset) per message, written in one pack."""

    def write(self, stream) -> None:
        pairs = 16 * len(self.records)
        stream.write(INDEX.pack(Opcode.MESSAGE_INDEX, 2 + 4 + pairs, self.channel_id, pairs)
                     + struct.pack(f"<{2 * len(self.records)}Q", *itertools.chain.from_iterable(self.records)))


class Zstd:
    """What mcap.writer calls as its `zstandard` module while a FastWriter finishes a chunk."""

    def __init__(self, level: int):
        self.compress = zstandard.ZstdCompressor(level=level).compress


class FastWriter(Writer):
    def __init__(self, *args, level: int | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self.zstd = None if level is None else Zstd(level)

    def _Writer__finalize_chunk(self) -> None:
        if self.zstd is None:
            return super()._Writer__finalize_chunk()
        library, mcap.writer.zstandard = mcap.writer.zstandard, self.zstd  # (one writer per thread here)
        try:
            super()._Writer__finalize_chunk()
        finally:
            mcap.writer.zstandard = library

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0) -> None:
        self.add_messages([(channel_id, log_time, data, publish_time, sequence)])

    def add_messages(self, messages) -> None:
        """`add_message(channel_id, log_time, data, publish_time, sequence)` for each tuple, in
        order, with the same file as a result, in one loop."""
        chunk = self._Writer__chunk_builder
        if chunk is None:
            for message in messages:  # unchunked files are written the library's way
                super().add_message(*message)
            return
        stats, limit, pack, opcode = self._Writer__statistics, self._Writer__chunk_size, HEAD.pack, Opcode.MESSAGE
        counts, indices = stats.channel_message_counts, chunk.message_indices
        buffer = chunk.record_writer._buffer
        for channel_id, log_time, data, publish_time, sequence in messages:
            if stats.message_count == 0 or log_time < stats.message_start_time:
                stats.message_start_time = log_time
            if log_time > stats.message_end_time:
                stats.message_end_time = log_time
            counts[channel_id] += 1
            stats.message_count += 1
            if chunk.num_messages == 0 or log_time < chunk.message_start_time:
                chunk.message_start_time = log_time
            if log_time > chunk.message_end_time:
                chunk.message_end_time = log_time
            index = indices.get(channel_id)
            if index is None:
                index = indices[channel_id] = FastIndex(channel_id=channel_id, records=[])
            index.records.append((log_time, buffer.tell()))
            chunk.num_messages += 1
            buffer.write(pack(opcode, FIXED + len(data), channel_id, sequence, log_time, publish_time))
            buffer.write(data)
            if buffer.tell() > limit:  # what __maybe_finalize_chunk tests, after each message
                self._Writer__finalize_chunk()
                indices, buffer = chunk.message_indices, chunk.record_writer._buffer
