"""The exchange of bench/ceiling.py on dora-rs instead of zenoh: a world node, K agent nodes and
a passive monitor node, one reading and one command per robot per tick on per-robot outputs, no
steering work. The nodes run in their own environment (`make bench-dora` makes .venv-dora with
dora-rs and its CLI); this package only writes the dataflow and reads the result."""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).parent
KICK = "dora/timer/millis/500"  # starts the world once every node is up, and resends a stalled tick


def dataflow(robots: int, agents: int, ticks: int, out: Path, policy: str | None = None) -> str:
    """The dataflow YAML: robot i's reading `w/r<i>` goes to agent a<k> (k = i·K/N), its command
    `a<k>/c<i>` back to the world and both to the monitor; `policy`: every input's queue_policy
    (None: dora's default, which drops the oldest). dora hands each node its part of the dataflow
    in one environment variable, which the kernel caps at 128 kB: hence the short names."""
    blocks = [range(k * robots // agents, (k + 1) * robots // agents) for k in range(agents)]
    owner = {i: k for k, block in enumerate(blocks) for i in block}

    def wire(name: str, source: str) -> str:
        if policy is None:
            return f"      {name}: {source}"
        return f"      {name}: {{source: {source}, queue_policy: {policy}}}"

    commands = [wire(f"c{i}", f"a{owner[i]}/c{i}") for i in range(robots)]
    readings = [wire(f"r{i}", f"w/r{i}") for i in range(robots)]
    lines = [
        "nodes:",
        "  - id: w",
        f"    path: {HERE / 'world.py'}",
        "    env:",
        f"      ROBOTS: {robots}",
        f"      TICKS: {ticks}",
        f"      OUT: {out}",
        "    inputs:",
        f"      kick: {KICK}",
        *commands,
        "    outputs:",
        *[f"      - r{i}" for i in range(robots)],
    ]
    for k, block in enumerate(blocks):
        lines += [
            f"  - id: a{k}",
            f"    path: {HERE / 'agent.py'}",
            "    inputs:",
            *[readings[i] for i in block],
            "    outputs:",
            *[f"      - c{i}" for i in block],
        ]
    lines += ["  - id: m", f"    path: {HERE / 'monitor.py'}", "    inputs:", *readings, *commands]
    return "\n".join(lines) + "\n"
