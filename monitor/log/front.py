"""One port for every Foxglove client. foxglove-sdk's server speaks the Foxglove WebSocket protocol
under the subprotocol name `foxglove.sdk.v1` only, and refuses with HTTP 400 a client that offers
the protocol's original name alone, `foxglove.websocket.v1` (Lichtblick, older Foxglove builds,
the `@foxglove/ws-protocol` client library). The two names are one protocol (foxglove-sdk keeps
it so: github.com/orgs/foxglove/discussions/1131; Lichtblick's pull request 819 serves both).

The front listens on the live view's port and passes every connection through, byte for byte, to
the SDK's server on a loopback port of its own, except the handshake of a client that offers only
the original name: its request offers the SDK's name instead, and the reply names the original
again. Nothing else depends on the name: not the frames, not Sec-WebSocket-Accept (RFC 6455, 4.2.2).
Each direction reads only as fast as the other end takes it, so a viewer that reads nothing
backs up into the SDK's per-viewer backlog, which drops its oldest messages, as on a direct
connection."""

from __future__ import annotations

import asyncio
import logging
import threading

log = logging.getLogger("tether.monitor")
SDK = "foxglove.sdk.v1"
LEGACY = "foxglove.websocket.v1"
HEADER = b"sec-websocket-protocol"
END = b"\r\n\r\n"
HEAD_LIMIT = 1 << 16  # bytes of an HTTP request or reply head at most
CHUNK = 1 << 16


def offered(head: bytes) -> list[str]:
    """The subprotocols an HTTP upgrade request (or reply) names, in order."""
    names = []
    for line in head.split(b"\r\n")[1:]:
        name, colon, value = line.partition(b":")
        if colon and name.strip().lower() == HEADER:
            names += [v.strip().decode("latin-1") for v in value.split(b",") if v.strip()]
    return names


def _named(head: bytes, name: str) -> bytes:
    """`head` with its Sec-WebSocket-Protocol headers replaced by one naming `name` alone."""
    lines = head.split(b"\r\n")
    kept = [line for line in lines[1:] if line.partition(b":")[0].strip().lower() != HEADER or b":" not in line]
    at = len(kept) - 2 if kept[-2:] == [b"", b""] else len(kept)  # before the blank line that ends the head
    kept.insert(at, b"Sec-WebSocket-Protocol: " + name.encode())
    return b"\r\n".join([lines[0], *kept])


def request(head: bytes) -> tuple[bytes, bool]:
    """(the request head to pass on to the SDK's server, whether its reply must be renamed): a
    client that offers the SDK's name, or neither name, is passed on as it is."""
    names = offered(head)
    if SDK in names or LEGACY not in names:
        return head, False
    return _named(head, SDK), True


def reply(head: bytes) -> bytes:
    """The SDK server's reply to a client that offered only the original name, naming it again."""
    return _named(head, LEGACY) if SDK in offered(head) else head


class Front:
    """The live view's public port, in front of the SDK's server at 127.0.0.1:`upstream`, served
    by an asyncio loop on a thread of its own."""

    def __init__(self, host: str, port: int, upstream: int):
        self.upstream = upstream
        self.loop = asyncio.new_event_loop()
        self.writers: set[asyncio.StreamWriter] = set()
        try:
            self.server = self.loop.run_until_complete(asyncio.start_server(self._client, host, port))
        except BaseException:
            self.loop.close()
            raise
        self.port = self.server.sockets[0].getsockname()[1]
        self.thread = threading.Thread(target=self.loop.run_forever, name="tether-live-front", daemon=True)
        self.thread.start()

    async def _client(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        up_writer = None
        self.writers.add(writer)
        try:
            head = await _head(reader)
            if head is None:
                return
            head, rename = request(head)
            up_reader, up_writer = await asyncio.open_connection("127.0.0.1", self.upstream, limit=HEAD_LIMIT)
            self.writers.add(up_writer)
            up_writer.write(head)
            if rename:
                answer = await _head(up_reader)
                if answer is None:
                    return
                writer.write(reply(answer))
            both = [asyncio.ensure_future(_pipe(reader, up_writer)), asyncio.ensure_future(_pipe(up_reader, writer))]
            _, pending = await asyncio.wait(both, return_when=asyncio.FIRST_COMPLETED)
            for task in pending:
                task.cancel()
        except OSError as exc:
            log.debug("live viewer connection: %s", exc)
        finally:
            for w in (writer, up_writer):
                if w is not None:
                    self.writers.discard(w)
                    w.close()

    def stop(self, timeout: float = 2.0) -> None:
        """Stop listening and close every connection through the front."""

        def close() -> None:
            self.server.close()
            for w in list(self.writers):
                w.close()
            self.loop.call_later(0.05, self.loop.stop)

        if self.loop.is_running():
            self.loop.call_soon_threadsafe(close)
            self.thread.join(timeout)


async def _head(reader: asyncio.StreamReader) -> bytes | None:
    """An HTTP head, up to and with its blank line (None: the connection ended first, or sent
    more than HEAD_LIMIT bytes without one)."""
    try:
        return await reader.readuntil(END)
    except (asyncio.IncompleteReadError, asyncio.LimitOverrunError):
        return None


async def _pipe(source: asyncio.StreamReader, sink: asyncio.StreamWriter) -> None:
    try:
        while data := await source.read(CHUNK):
            sink.write(data)
            await sink.drain()
    except OSError:
        pass
