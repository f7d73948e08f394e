"""A deliberately misbehaving agent, for the audit's tests only: the real agent process (its
claims, the wire contract, zenoh) whose controllers command every step times SCALE.

    python misbehaving_agent.py RUN ROBOTS SCALE AGENT_ID ENDPOINT...
"""

import sys

from agents import controller, node
from tether import bus, launch
from tether.wire import Command


class Misbehaving(controller.Controller):
    scale = 1.0

    def handle(self, payload: bytes) -> Command:
        command = super().handle(payload)
        return Command(command.tick, command.step * self.scale, command.agent)


def main(run: str, robots: str, scale: str, agent: str, *connect: str) -> None:
    Misbehaving.scale = float(scale)
    node.Controller = Misbehaving
    bus.stop_on_sigterm()
    node.main(bus.config("peer", ["tcp/127.0.0.1:0"], connect), run, launch.parse_robots(robots), agent)


if __name__ == "__main__":
    main(*sys.argv[1:])
