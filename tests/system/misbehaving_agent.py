"""A deliberately misbehaving agent, for the audit's tests only: the real agent process (its
claims, the wire contract, zenoh) whose law commands every step times SCALE.

    python misbehaving_agent.py RUN ROBOTS SCALE AGENT_ID ENDPOINT...
"""

import sys

from tether import bus, law, options


def main(run: str, robots: str, scale: str, agent: str, *connect: str) -> None:
    from tether.agents import node

    def scaled(params, readings):
        return law.steer(params, readings).steps * float(scale)

    bus.stop_on_signals()
    node.main(bus.config("peer", ["tcp/127.0.0.1:0"], connect), run, options.indices(robots), agent, steer=scaled)


if __name__ == "__main__":
    main(*sys.argv[1:])
