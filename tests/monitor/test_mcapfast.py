"""The faster add_message writes the same file as mcap's own, byte for byte."""

import io

import mcap.writer
import numpy as np
import zstandard
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from monitor.mcapfast import FastWriter


def written(kind, chunk_size: int, compression=CompressionType.ZSTD, batch: int = 0, **options) -> bytes:
    """2000 messages on 3 channels; with `batch`, handed to add_messages that many at a time."""
    stream = io.BytesIO()
    writer = kind(stream, chunk_size=chunk_size, compression=compression, **options)
    writer.start(profile="", library="test")
    schema = writer.register_schema("s", "jsonschema", b"{}")
    channels = [writer.register_channel(f"/c{k}", "json", schema) for k in range(3)]
    rng = np.random.default_rng(1)
    messages = []
    for k in range(2000):  # log times out of order now and then, empty and large messages, many chunks
        t = int(1e9 + k * 1000 + rng.integers(-5000, 5000))
        messages.append((channels[k % 3], t, bytes(rng.integers(0, 256, k % 300, dtype=np.uint8)), t + 7, k))
    for k in range(0, len(messages), batch or 1):
        if batch:
            writer.add_messages(messages[k : k + batch])
        else:
            writer.add_message(*messages[k])
    writer.add_metadata("m", {"a": "b"})
    writer.finish()
    return stream.getvalue()


def test_the_fast_writer_writes_what_mcap_writes():
    for chunk_size, compression in (
        (1 << 20, CompressionType.ZSTD),
        (4096, CompressionType.ZSTD),
        (4096, CompressionType.NONE),
    ):
        fast = written(FastWriter, chunk_size, compression)
        assert fast == written(Writer, chunk_size, compression)
        for batch in (1, 7, 2000):  # a batch crossing chunk boundaries too
            assert written(FastWriter, chunk_size, compression, batch=batch) == fast
    messages = list(make_reader(io.BytesIO(fast)).iter_messages())
    assert sorted(m.sequence for _, _, m in messages) == list(range(2000))


def test_a_zstd_level_changes_the_chunks_not_the_messages():
    library, fast = written(Writer, 4096), written(FastWriter, 4096, level=1)
    assert fast != library
    read = [
        [
            (c.topic, m.log_time, m.publish_time, m.sequence, m.data)
            for _, c, m in make_reader(io.BytesIO(f)).iter_messages()
        ]
        for f in (library, fast)
    ]
    assert read[0] == read[1] and len(read[0]) == 2000
    assert mcap.writer.zstandard is zstandard  # the library's module is back once each chunk is written
