"""The dora-rs variant's dataflow wires the ceiling's exchange (dora itself runs under
`make bench-dora`, in its own environment)."""

import re
from pathlib import Path

from bench.dora import dataflow


def test_each_robot_s_reading_reaches_its_agent_and_its_command_the_world_and_monitor(tmp_path):
    text = dataflow(5, 2, 10, tmp_path / "out.json")
    nodes = dict(re.findall(r"  - id: (\w+)\n(.*?)(?=\n  - id: |\Z)", text, re.S))
    assert set(nodes) == {"w", "a0", "a1", "m"}
    assert "ROBOTS: 5" in nodes["w"] and "TICKS: 10" in nodes["w"] and f"OUT: {tmp_path / 'out.json'}" in nodes["w"]
    owner = {0: 0, 1: 0, 2: 1, 3: 1, 4: 1}
    for i, k in owner.items():
        assert f"      - r{i}\n" in nodes["w"] + "\n" and f"      c{i}: a{k}/c{i}" in nodes["w"]
        assert f"      r{i}: w/r{i}" in nodes[f"a{k}"] and f"      - c{i}" in nodes[f"a{k}"]
        assert f"      r{i}: w/r{i}" in nodes["m"] and f"      c{i}: a{k}/c{i}" in nodes["m"]
        assert f"r{i}: w/r{i}" not in nodes[f"a{1 - k}"]
    for script in ("world.py", "agent.py", "monitor.py"):
        assert str(Path(__file__).resolve().parents[2] / "bench" / "dora" / script) in text


def test_a_queue_policy_applies_to_every_input(tmp_path):
    text = dataflow(3, 1, 10, tmp_path / "out.json", "backpressure")
    assert text.count("queue_policy: backpressure") == 3 + 3 + 6  # the world's, the agent's, the monitor's
    assert "queue_policy:" not in dataflow(3, 1, 10, tmp_path / "out.json")
