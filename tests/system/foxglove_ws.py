"""A plain Foxglove WebSocket protocol client on `websockets`, for the tests of the live view: no
foxglove package and none of tether's own code, only the published protocol
(github.com/foxglove/ws-protocol, docs/spec.md; subprotocol "foxglove.sdk.v1").

  server -> client text: serverInfo, advertise, unadvertise, status, ...
  server -> client binary: opcode 1 messageData = u8 1, u32 subscription id, u64 log time, payload
  client -> server text: subscribe {subscriptions: [{id, channelId}]}, advertise {channels: [...]}
  client -> server binary: opcode 1 client message data = u8 1, u32 client channel id, payload
"""

from __future__ import annotations

import base64
import json
import socket
import struct
import time

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.sdk.v1"


class Client:
    def __init__(self, url: str, timeout: float = 10.0):
        self.ws = connect(
            url, subprotocols=[SUBPROTOCOL], open_timeout=timeout, max_size=None, compression=None, legacy=True
        )
        self.timeout = timeout
        self.channels: dict[int, dict] = {}
        self.subscriptions: dict[int, dict] = {}
        self._ids = iter(range(1, 1 << 30))
        self.server_info = self.expect("serverInfo")

    @classmethod
    def when_up(cls, url: str, within: float = 60.0) -> Client:
        """Connect as soon as the server listens."""
        until = time.monotonic() + within
        while True:
            try:
                return cls(url)
            except (OSError, TimeoutError):
                if time.monotonic() > until:
                    raise
                time.sleep(0.2)

    def recv(self, timeout: float | None = None):
        """("json", message) or ("message", topic, log time, payload); advertise updates the channels."""
        frame = self.ws.recv(timeout=self.timeout if timeout is None else timeout)
        if isinstance(frame, str):
            message = json.loads(frame)
            if message.get("op") == "advertise":
                self.channels.update({c["id"]: c for c in message["channels"]})
            return "json", message
        if frame[0] == 1:
            subscription, log_time = struct.unpack_from("<IQ", frame, 1)
            return "message", self.subscriptions[subscription]["topic"], log_time, bytes(frame[13:])
        return "binary", frame[0], bytes(frame[1:])

    def expect(self, op: str) -> dict:
        until = time.monotonic() + self.timeout
        while time.monotonic() < until:
            kind, *rest = self.recv(max(0.01, until - time.monotonic()))
            if kind == "json" and rest[0].get("op") == op:
                return rest[0]
        raise TimeoutError(op)

    def wait_channels(self, topics: set[str]) -> dict[str, dict]:
        until = time.monotonic() + self.timeout
        while not topics <= {c["topic"] for c in self.channels.values()}:
            if time.monotonic() > until:
                raise TimeoutError(f"never advertised: {topics - {c['topic'] for c in self.channels.values()}}")
            self.recv(max(0.01, until - time.monotonic()))
        return {c["topic"]: c for c in self.channels.values() if c["topic"] in topics}

    def subscribe(self, topics) -> None:
        by_topic = {c["topic"]: c for c in self.channels.values()}
        wanted = []
        for topic in topics:
            number = next(self._ids)
            self.subscriptions[number] = by_topic[topic]
            wanted.append({"id": number, "channelId": by_topic[topic]["id"]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": wanted}))

    def messages(self, until, timeout: float | None = None) -> list[tuple[str, int, bytes]]:
        """messageData frames as (topic, log time, payload) until `until(frames)` holds."""
        out, deadline = [], time.monotonic() + (self.timeout if timeout is None else timeout)
        while not until(out):
            if time.monotonic() > deadline:
                raise TimeoutError(f"{len(out)} messages, and not what was waited for")
            kind, *rest = self.recv(max(0.01, deadline - time.monotonic()))
            if kind == "message":
                out.append(tuple(rest))
        return out

    def advertise(self, topic: str, encoding: str, schema_name: str) -> int:
        number = next(self._ids)
        self.ws.send(
            json.dumps(
                {
                    "op": "advertise",
                    "channels": [{"id": number, "topic": topic, "encoding": encoding, "schemaName": schema_name}],
                }
            )
        )
        return number

    def publish(self, channel: int, payload: bytes) -> None:
        self.ws.send(struct.pack("<BI", 1, channel) + payload)

    def close(self) -> None:
        self.ws.close()


def decoder(channel: dict):
    """The message class of an advertised protobuf channel, from its base64 FileDescriptorSet."""
    assert channel["encoding"] == "protobuf" and channel["schemaEncoding"] == "protobuf"
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"])).file
    pool = descriptor_pool.DescriptorPool()
    added: set[str] = set()
    by_name = {f.name: f for f in files}

    def add(name: str) -> None:
        if name not in added:
            for dependency in by_name[name].dependency:
                add(dependency)
            pool.Add(by_name[name])
            added.add(name)

    for name in by_name:
        add(name)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


class Stalled:
    """A viewer that connects, subscribes to everything, and then never reads (a frozen tab)."""

    def __init__(self, host: str, port: int, channel_ids: list[int]):
        self.sock = socket.create_connection((host, port))
        key = base64.b64encode(b"0123456789abcdef").decode()
        self.sock.sendall(
            (
                f"GET / HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                f"Sec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n"
            ).encode()
        )
        reply = b""
        while b"\r\n\r\n" not in reply:
            reply += self.sock.recv(4096)
        assert b" 101 " in reply.split(b"\r\n", 1)[0], reply[:200]
        text = json.dumps(
            {"op": "subscribe", "subscriptions": [{"id": k + 1, "channelId": c} for k, c in enumerate(channel_ids)]}
        ).encode()
        mask = b"\x00\x00\x00\x00"
        header = (
            bytes([0x81, 0x80 | 126]) + struct.pack(">H", len(text))
            if len(text) > 125
            else bytes([0x81, 0x80 | len(text)])
        )
        self.sock.sendall(header + mask + text)  # a zero mask leaves the payload as it is
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)

    def close(self) -> None:
        self.sock.close()
