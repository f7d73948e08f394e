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
