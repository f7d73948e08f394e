"""The live view: the run served over the Foxglove WebSocket protocol by foxglove-sdk's server,
with the log's own channels and schemas (`tether.monitor.log.channels`), so the shipped layout
works on a live connection as on a file. A viewer that connects late is sent the last full scene
at once; a viewer that is slow or reads nothing loses the oldest of its messages (a short
backlog), never slows the run. A viewer may publish a new leader target on /leader/target.
Viewers that speak the protocol's original subprotocol name (`foxglove.websocket.v1`) are
served on the same port as those that speak the SDK's (`front.py`)."""

from __future__ import annotations

import json
import logging
import queue
import threading

import foxglove
from foxglove.websocket import Capability, ServerListener

from tether.monitor.log import events, robots, world
from tether.monitor.log.channels import Sink
from tether.monitor.log.front import Front
from tether.monitor.log.scene import SCENE

log = logging.getLogger("tether.monitor")
PORT = 8765  # Foxglove's own default
TOPICS = frozenset(
    {
        SCENE,
        events.EVENTS,
        world.STATE,
        world.STATUS,
        world.CONNECTIVITY,
        world.TARGET,
        world.GROUP,
        robots.VIOLATIONS,
        robots.STATS,
    }
)  # the per-tick robots' records stay in the file
BACKLOG = 64  # messages queued per viewer before its oldest are dropped
STOP_WAIT = 2.0  # seconds the server may take to close its viewers' connections
TARGET_TOPIC = "/leader/target"
TARGET_ENCODING = "json"
JOIN_TOPIC, LEAVE_TOPIC = "/robots/join", "/robots/leave"
"""A viewer's requests that a robot join (a point, as on /leader/target) or leave ({"robot": N,
"split": false}) the group (§VII); the monitor forwards them to the world, which judges them."""
CLIENT_TOPICS = (TARGET_TOPIC, JOIN_TOPIC, LEAVE_TOPIC)


def leave_of(message: dict) -> tuple[int, bool]:
    """The robot and `split` flag of a /robots/leave message ({"robot": N, "split": bool}); ValueError
    for anything else."""
    if not isinstance(message, dict) or "robot" not in message:
        raise ValueError('a leave message is a JSON object {"robot": N}')
    robot, split = message["robot"], message.get("split", False)
    if isinstance(robot, bool) or not isinstance(robot, int) or not isinstance(split, bool):
        raise ValueError(f"a leave names a robot index and an optional split flag, got {message!r}")
    return robot, split


def target_of(message: dict, dim: int) -> list[float]:
    """The point of a /leader/target message in a `dim`-D run. Accepted shapes (JSON):
    {"x": .., "y": .., "z": ..} (foxglove.Point3, as a Publish panel sends it), {"point": {x, y, z}}
    (geometry_msgs/PointStamped), {"pose": {"position": {x, y, z}}} (geometry_msgs/PoseStamped),
    {"position": {x, y, z}} (foxglove.Pose), or {"target": [x, y(, z)]}. A point's missing z is 0,
    and a 2D run drops a zero z (a point clicked on its plane); the world judges the rest
    (tether.model.course.check_target). ValueError for anything else."""
    if not isinstance(message, dict):
        raise ValueError(f"a target message is a JSON object, got {type(message).__name__}")
    if isinstance(message.get("target"), list):
        values = message["target"]
    else:
        pose = message.get("pose") or {}
        point = message.get("point") or pose.get("position") or message.get("position") or message
        if not isinstance(point, dict) or not {"x", "y"} <= set(point):
            raise ValueError("a target message has x and y (a point, a pose, or a 'target' list)")
        values = [point["x"], point["y"], point.get("z", 0.0)]
        if dim == 2 and values[2] == 0:
            values = values[:2]
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        raise ValueError(f"a target is numbers, got {values!r}")
    return [float(v) for v in values]


class Listener(ServerListener):
    """Runs on the server's own threads: it only hands things to the monitor's loop."""

    def __init__(self, view: LiveView, dim: int):
        self.view, self.dim = view, dim
        self.channels: dict[tuple[int, int], str] = {}
        self.topics: dict[tuple[int, int], str] = {}

    def on_subscribe(self, client, channel) -> None:
        if channel.topic == SCENE:
            self.view.subscribed.set()

    def on_client_advertise(self, client, channel) -> None:
        if channel.topic in CLIENT_TOPICS and channel.encoding == TARGET_ENCODING:
            self.channels[client.id, channel.id] = channel.schema_name or ""
            self.topics[client.id, channel.id] = channel.topic
        else:
            self.view.refused.put(
                (
                    f"viewer {client.id}",
                    f"publishes {channel.topic!r} in {channel.encoding!r}: only "
                    f"{', '.join(map(repr, CLIENT_TOPICS))} in {TARGET_ENCODING!r} are taken",
                )
            )

    def on_client_unadvertise(self, client, client_channel_id) -> None:
        self.channels.pop((client.id, client_channel_id), None)
        self.topics.pop((client.id, client_channel_id), None)

    def on_message_data(self, client, client_channel_id, data) -> None:
        if (client.id, client_channel_id) not in self.channels:
            return
        source = f"viewer {client.id}"
        topic = self.topics.get((client.id, client_channel_id), TARGET_TOPIC)
        if topic != TARGET_TOPIC:
            try:
                message = json.loads(bytes(data))
                wanted = ("join", target_of(message, self.dim)) if topic == JOIN_TOPIC else ("leave", leave_of(message))
            except (ValueError, UnicodeDecodeError) as exc:
                self.view.refused.put((source, f"sent an unreadable request on {topic}: {exc}"))
                return
            self.view.groups.put((source, *wanted))
            return
        try:
            point = target_of(json.loads(bytes(data)), self.dim)
        except (ValueError, UnicodeDecodeError) as exc:
            self.view.refused.put((source, f"sent an unreadable target: {exc}"))
            return
        self.view.targets.put((source, point))


class LiveView:
    """The WebSocket server on a context of its own; what viewers asked for waits in `targets`."""

    def __init__(self, dim: int, host: str = "127.0.0.1", port: int = PORT, name: str = "tether"):
        self.context = foxglove.Context()
        self.sink = Sink(self.context, TOPICS)
        self.targets: queue.SimpleQueue = queue.SimpleQueue()  # (source, [x, y, z])
        self.refused: queue.SimpleQueue = queue.SimpleQueue()  # (source, why)
        self.groups: queue.SimpleQueue = (
            queue.SimpleQueue()
        )  # (source, "join", point) or (source, "leave", (robot, split))
        self.subscribed = threading.Event()
        self.server = foxglove.start_server(  # on loopback: viewers come through the front (front.py)
            name=name,
            host="127.0.0.1",
            port=0,
            context=self.context,
            capabilities=[Capability.ClientPublish],
            supported_encodings=[TARGET_ENCODING],
            server_listener=Listener(self, dim),
            message_backlog_size=BACKLOG,
        )
        try:
            self.front = Front(host, port, self.server.port)  # both subprotocols' clients, on one port
        except BaseException:
            self.server.stop()
            raise
        self.port = self.front.port
        log.info("live view on ws://%s:%d (Foxglove: open a connection, Foxglove WebSocket)", host, self.port)

    def joined(self) -> bool:
        """Whether a viewer subscribed to the scene since the last call."""
        if self.subscribed.is_set():
            self.subscribed.clear()
            return True
        return False

    def wanted(self) -> list[tuple[str, list[float]]]:
        out = []
        while True:
            try:
                out.append(self.targets.get_nowait())
            except queue.Empty:
                return out

    def requests(self) -> list[tuple]:
        """The joins and leaves viewers asked for since the last call."""
        out = []
        while True:
            try:
                out.append(self.groups.get_nowait())
            except queue.Empty:
                return out

    def refusals(self) -> list[tuple[str, str]]:
        out = []
        while True:
            try:
                out.append(self.refused.get_nowait())
            except queue.Empty:
                return out

    def stop(self, timeout: float = STOP_WAIT) -> None:
        """Stop serving. The SDK's stop waits for every viewer's connection to close, and a viewer
        that reads nothing never lets its own close: it is given `timeout` seconds, then left to
        the process's exit."""
        self.front.stop(timeout)
        stopping = threading.Thread(target=self.server.stop, name="tether-live-stop", daemon=True)
        stopping.start()
        stopping.join(timeout)
        if stopping.is_alive():
            log.warning("a live viewer did not let its connection close within %g s; leaving it", timeout)
