"""The log's channels, and how each record is written on them: tether's own records as protobuf
(schemas: tether.proto), the scene and the events as Foxglove's own messages (the scene's bytes
come ready from scene.py). Every record is encoded once and logged on each sink that carries its
topic: the MCAP file (every topic) and, if one is served, the live view (what a viewer watches).
Everything recorded goes through here."""

from __future__ import annotations

from dataclasses import dataclass

import foxglove
from foxglove.messages import Log, SceneUpdate
from google.protobuf import descriptor_pb2

from tether.monitor.log import events, robots, tether_pb2, world
from tether.monitor.log import records as r
from tether.monitor.log.scene import SCENE, Scene
from tether.wire import AgentStats, GroupChange, State, Status, TargetChange


def descriptor_set() -> bytes:
    """The FileDescriptorSet of tether.proto: what a protobuf schema record carries."""
    file = descriptor_pb2.FileDescriptorProto()
    tether_pb2.DESCRIPTOR.CopyToProto(file)
    return descriptor_pb2.FileDescriptorSet(file=[file]).SerializeToString()


PROTOBUF = "protobuf"
PROTO = {
    world.STATE: "tether.WorldState",
    world.STATUS: "tether.WorldStatus",
    world.CONNECTIVITY: "tether.Connectivity",
    world.TARGET: "tether.TargetChange",
    world.GROUP: "tether.GroupChange",
    robots.READINGS: "tether.Readings",
    robots.COMMANDS: "tether.Commands",
    robots.VIOLATIONS: "tether.Violation",
    robots.STATS: "tether.AgentStats",
}
TOPICS = (SCENE, events.EVENTS, *PROTO)


def schemas() -> dict[str, foxglove.Schema]:
    data = descriptor_set()
    found = {topic: foxglove.Schema(name=name, encoding=PROTOBUF, data=data) for topic, name in PROTO.items()}
    return {SCENE: SceneUpdate.get_schema(), events.EVENTS: Log.get_schema(), **found}


@dataclass(frozen=True)
class Sink:
    """Where records go: a foxglove.Context with its sinks (an MCAP writer, a WebSocket server),
    and the topics it carries."""

    context: foxglove.Context
    topics: frozenset[str]


class Channels:
    def __init__(self, scene: Scene, sinks: list[Sink]):
        known = schemas()
        self.scene = scene
        self.sinks = [
            {
                topic: foxglove.Channel(topic, message_encoding=PROTOBUF, schema=known[topic], context=sink.context)
                for topic in TOPICS
                if topic in sink.topics
            }
            for sink in sinks
        ]
        self.frame: tuple[bytes, int] | None = None  # the last full /scene frame, for a viewer that connects late

    def write(self, entries: list[r.Entry]) -> None:
        for entry in entries:
            for topic, data in self.encode(entry):
                for channels in self.sinks:
                    channel = channels.get(topic)
                    if channel is not None:
                        channel.log(data, log_time=entry.log_time)

    def encode(self, entry: r.Entry) -> list[tuple[str, bytes]]:
        """(topic, protobuf bytes) of one record: a violation is a record and a ring on the scene."""
        m, ns = entry.message, entry.log_time
        if isinstance(m, r.Event):
            return [(events.EVENTS, events.event(ns, m).encode())]
        if isinstance(m, r.Frame):
            frame = self.scene.frame(ns, m)
            self.frame = frame, ns
            return [(SCENE, frame)]
        if isinstance(m, r.Broken):
            return [(SCENE, self.scene.broken(ns, m))]
        if isinstance(m, r.Offence):
            ring = self.scene.violation(ns, m)
            return [(robots.VIOLATIONS, robots.violation(m).SerializeToString())] + (
                [] if ring is None else [(SCENE, ring)]
            )
        if isinstance(m, r.TickReadings):  # (the largest records come encoded)
            return [(robots.READINGS, robots.readings(m))]
        if isinstance(m, r.TickCommands):
            return [(robots.COMMANDS, robots.commands(m))]
        topic, message = self._proto(m)
        return [(topic, message.SerializeToString())]

    @staticmethod
    def _proto(m: object):
        if isinstance(m, State):
            return world.STATE, world.state(m)
        if isinstance(m, r.Link):
            return world.CONNECTIVITY, world.connectivity(m)
        if isinstance(m, Status):
            return world.STATUS, world.status(m)
        if isinstance(m, TargetChange):
            return world.TARGET, world.target(m)
        if isinstance(m, GroupChange):
            return world.GROUP, world.group(m)
        if isinstance(m, AgentStats):
            return robots.STATS, robots.stats(m)
        raise TypeError(f"no channel records a {type(m).__name__}")

    def resend_frame(self, sink: int) -> None:
        """Log the last full /scene frame again on one sink (a viewer that just subscribed)."""
        channel = self.sinks[sink].get(SCENE)
        if self.frame is not None and channel is not None:
            channel.log(self.frame[0], log_time=self.frame[1])

    def close(self) -> None:
        for channels in self.sinks:
            for channel in channels.values():
                channel.close()
