"""The log's channels on one foxglove.Context, and how each record is written on them: tether's
own records as protobuf (schemas: tether.proto), the scene and the events as Foxglove's own
typed messages. Everything recorded (the MCAP file, a live view) goes through here."""

from __future__ import annotations

import foxglove
from foxglove.channels import LogChannel, SceneUpdateChannel
from google.protobuf import descriptor_pb2

from tether.monitor.log import events, robots, tether_pb2, world
from tether.monitor.log import records as r
from tether.monitor.log.scene import SCENE, Scene
from tether.wire import AgentStats, State, Status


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
    robots.READINGS: "tether.Readings",
    robots.COMMANDS: "tether.Commands",
    robots.VIOLATIONS: "tether.Violation",
    robots.STATS: "tether.AgentStats",
}
TOPICS = (SCENE, events.EVENTS, *PROTO)


class Channels:
    def __init__(self, context: foxglove.Context, scene: Scene):
        data = descriptor_set()
        self.proto = {
            topic: foxglove.Channel(
                topic,
                message_encoding=PROTOBUF,
                context=context,
                schema=foxglove.Schema(name=name, encoding=PROTOBUF, data=data),
            )
            for topic, name in PROTO.items()
        }
        self.scene_channel = SceneUpdateChannel(SCENE, context=context)
        self.events = LogChannel(events.EVENTS, context=context)
        self.scene = scene
        self.last_frame: tuple[int, object] | None = None  # for a viewer that connects late

    def write(self, entry: r.Entry) -> None:
        m, ns = entry.message, entry.log_time
        if isinstance(m, r.Event):
            self.events.log(events.event(ns, m), log_time=ns)
        elif isinstance(m, r.Frame):
            frame = self.scene.frame(ns, m)
            self.last_frame = (ns, frame)
            self.scene_channel.log(frame, log_time=ns)
        elif isinstance(m, r.Broken):
            self.scene_channel.log(self.scene.broken(ns, m), log_time=ns)
        elif isinstance(m, r.Offence):
            self._proto(robots.VIOLATIONS, robots.violation(m), ns)
            ring = self.scene.violation(ns, m)
            if ring is not None:
                self.scene_channel.log(ring, log_time=ns)
        else:
            topic, message = self._encode(m)
            self._proto(topic, message, ns)

    def _encode(self, m: object):
        if isinstance(m, State):
            return world.STATE, world.state(m)
        if isinstance(m, r.Link):
            return world.CONNECTIVITY, world.connectivity(m)
        if isinstance(m, r.TickReadings):
            return robots.READINGS, robots.readings(m)
        if isinstance(m, r.TickCommands):
            return robots.COMMANDS, robots.commands(m)
        if isinstance(m, Status):
            return world.STATUS, world.status(m)
        if isinstance(m, AgentStats):
            return robots.STATS, robots.stats(m)
        raise TypeError(f"no channel records a {type(m).__name__}")

    def _proto(self, topic: str, message, ns: int) -> None:
        self.proto[topic].log(message.SerializeToString(), log_time=ns)

    def close(self) -> None:
        for channel in (*self.proto.values(), self.scene_channel, self.events):
            channel.close()
