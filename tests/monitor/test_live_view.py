"""What a live viewer may publish on /leader/target, and how the monitor reads it."""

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
