"""What a live viewer may publish on /leader/target, and how the monitor reads it."""

import json

import pytest

from tether.errors import OptionError
from tether.monitor.log.live import target_of
from tether.options import live


@pytest.mark.parametrize(
    "message, dim, point",
    [
        ({"x": 1, "y": 2}, 2, [1.0, 2.0]),
        ({"x": 1, "y": 2, "z": 0}, 2, [1.0, 2.0]),  # a point clicked on the plane of a 2D run
        ({"x": 1, "y": 2, "z": 3}, 2, [1.0, 2.0, 3.0]),  # not on it: the world refuses it
        ({"header": {"frame_id": "world"}, "point": {"x": 1.5, "y": -2, "z": 0}}, 2, [1.5, -2.0]),
        ({"pose": {"position": {"x": 4, "y": 5, "z": 6}, "orientation": {"w": 1}}}, 3, [4.0, 5.0, 6.0]),
        ({"position": {"x": 4, "y": 5}}, 3, [4.0, 5.0, 0.0]),
        ({"target": [7, 8]}, 2, [7.0, 8.0]),
        ({"target": [7, 8, 0]}, 2, [7.0, 8.0, 0.0]),  # a list is taken as given
    ],
)
def test_the_shapes_a_viewer_may_send(message, dim, point):
    assert target_of(message, dim) == point


@pytest.mark.parametrize("message", [[1, 2], {"y": 1}, {"point": {"x": "a", "y": 1}}, {"target": [1, True]}, "x"])
def test_anything_else_is_refused(message):
    with pytest.raises(ValueError):
        target_of(message, 2)


def test_the_live_address_is_loopback_unless_given():
    assert live("8765") == ("127.0.0.1", 8765)
    assert live("0.0.0.0:9000") == ("0.0.0.0", 9000)
    for bad in ("", "x", "host:", "1:99999"):
        with pytest.raises(OptionError, match="--live"):
            live(bad)


def test_the_handshake_is_renamed_only_for_a_client_that_offers_the_original_name_alone():
    from tether.monitor.log import front

    def head(*protocols):
        lines = [b"GET / HTTP/1.1", b"Host: x", b"Upgrade: websocket"]
        lines += [b"Sec-WebSocket-Protocol: " + p.encode() for p in protocols]
        return b"\r\n".join(lines) + b"\r\n\r\n"

    renamed, rename = front.request(head(front.LEGACY))
    assert rename and front.offered(renamed) == [front.SDK] and renamed.endswith(b"\r\n\r\n")
    assert renamed.startswith(b"GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\n")
    for as_is in (head(front.SDK), head(f"{front.LEGACY}, {front.SDK}"), head(front.LEGACY, front.SDK), head("x")):
        assert front.request(as_is) == (as_is, False)
    answer = b"HTTP/1.1 101 Switching Protocols\r\nsec-websocket-protocol: foxglove.sdk.v1\r\nX: y\r\n\r\n"
    assert front.offered(front.reply(answer)) == [front.LEGACY] and b"X: y\r\n" in front.reply(answer)


def test_the_live_view_serves_clients_of_either_subprotocol_name_on_one_port():
    """The SDK's server, and the front before it: a client offering `foxglove.websocket.v1` alone
    (Lichtblick, @foxglove/ws-protocol) and one offering `foxglove.sdk.v1` are both served, with
    the name each offered; a client offering neither is refused, as by the SDK's server."""
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    from tether.monitor.log.front import LEGACY, SDK
    from tether.monitor.log.live import LiveView

    view = LiveView(2, "127.0.0.1", 0)
    try:
        url = f"ws://127.0.0.1:{view.port}"
        for name in (LEGACY, SDK):
            with connect(url, subprotocols=[name], open_timeout=10) as ws:
                assert ws.subprotocol == name
                info = json.loads(ws.recv(timeout=10))
                assert info["op"] == "serverInfo" and "clientPublish" in info["capabilities"]
        with pytest.raises(InvalidStatus):
            connect(url, subprotocols=["something.else"], open_timeout=10)
    finally:
        view.stop()


def test_a_viewer_asks_robots_to_join_and_leave():
    """/robots/join takes a point as /leader/target does, /robots/leave {"robot": N, "split": bool}
    (§VII); what it cannot read is refused with its reason, and the world judges the rest."""
    import json
    import queue
    from types import SimpleNamespace

    from tether.monitor.log.live import JOIN_TOPIC, LEAVE_TOPIC, Listener, leave_of

    view = SimpleNamespace(groups=queue.SimpleQueue(), refused=queue.SimpleQueue(), targets=queue.SimpleQueue())
    listener = Listener(view, 2)  # type: ignore[arg-type]
    client = SimpleNamespace(id=1)
    for channel, topic in ((1, JOIN_TOPIC), (2, LEAVE_TOPIC)):
        listener.on_client_advertise(client, SimpleNamespace(id=channel, topic=topic, encoding="json", schema_name=""))
    for channel, message in ((1, {"x": 3, "y": 4}), (2, {"robot": 7}), (2, {"robot": 2, "split": True}), (2, [1])):
        listener.on_message_data(client, channel, json.dumps(message).encode())
    got = [view.groups.get_nowait() for _ in range(view.groups.qsize())]
    assert got == [
        ("viewer 1", "join", [3.0, 4.0]),
        ("viewer 1", "leave", (7, False)),
        ("viewer 1", "leave", (2, True)),
    ]
    assert "unreadable request on /robots/leave" in view.refused.get_nowait()[1]
    for bad in ({"robot": "7"}, {"robot": True}, {"robot": 1, "split": 1}, {}):
        with pytest.raises(ValueError):
            leave_of(bad)
