"""The faster add_message writes the same file as mcap's own, byte for byte."""

import io

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from monitor.mcapfast import FastWriter


def written(kind, chunk_size: int, compression=CompressionType.ZSTD) -> bytes:
    stream = io.BytesIO()
    writer = kind(stream, chunk_size=chunk_size, compression=compression)
    writer.start(profile="", library="test")
    schema = writer.register_schema("s", "jsonschema", b"{}")
    channels = [writer.register_channel(f"/c{k}", "json", schema) for k in range(3)]
    rng = np.random.default_rng(1)
    for k in range(2000):  # log times out of order now and then, empty and large messages, many chunks
        t = int(1e9 + k * 1000 + rng.integers(-5000, 5000))
        writer.add_message(channels[k % 3], t, bytes(rng.integers(0, 256, k % 300, dtype=np.uint8)), t + 7, k)
    writer.add_metadata("m", {"a": "b"})
    writer.finish()
    return stream.getvalue()


def test_the_fast_writer_writes_what_mcap_writes():
    for chunk_size, compression in ((1 << 20, CompressionType.ZSTD), (4096, CompressionType.ZSTD),
                                    (4096, CompressionType.NONE)):
        fast = written(FastWriter, chunk_size, compression)
        assert fast == written(Writer, chunk_size, compression)
    messages = list(make_reader(io.BytesIO(fast)).iter_messages())
    assert sorted(m.sequence for _, _, m in messages) == list(range(2000))
