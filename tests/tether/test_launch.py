"""The launcher's pieces, and the zenoh configuration every process starts from."""

import io
import json

import pytest

from tether import bus
from tether.errors import ConfigError
from tether.launch import agent_commands, blocks, follow, run_name
from tether.options import indices


def test_blocks_cover_every_robot_once():
    for robots in (1, 5, 32, 1000):
        for parts in (1, 2, 3, 7):
            covered = [r for spec in blocks(robots, parts) for r in indices(spec)]
            assert covered == list(range(robots))


def test_the_agents_share_the_robots_and_the_last_takes_newcomers():
    """As `tether run` (and bench/bare.py) start them."""
    made = agent_commands("x", 32, 3, ["tcp/127.0.0.1:1", "tcp/127.0.0.1:2"])
    assert [args[args.index("--robots") + 1] for args in made] == blocks(32, 3)
    assert ["--newcomers" in args for args in made] == [False, False, True]
    for args in made:
        assert args[:3] == ["agent", "--run", "x"] and args[-4:] == [
            "--connect",
            "tcp/127.0.0.1:1",
            "--connect",
            "tcp/127.0.0.1:2",
        ]


def test_run_names_are_key_chunks():
    assert "/" not in run_name("examples/scenarios/x y.toml")


def test_the_progress_pipe_is_read_to_its_end_even_when_nothing_shows_it():
    """With -q nothing shows progress, but a pipe nobody reads fills (64 kB) and stalls the world."""
    lines = b"".join(b"progress %d 100000 250.0\n" % t for t in range(50_000))  # 1.2 MB of lines
    stream = io.BytesIO(lines)
    first: list = []
    follow(stream, None, first).join(10)
    assert stream.tell() == len(lines) and len(first) == 1  # the time of the first line (start-up's end)
    seen: list = []
    follow(io.BytesIO(b"noise\nprogress 7 10 3.5\n"), lambda *args: seen.append(args), first := []).join(10)
    assert seen == [(7, 10, 3.5)] and len(first) == 1


def test_config_is_hermetic_by_default():
    conf = bus.config("peer", ["tcp/127.0.0.1:0"], ["tcp/127.0.0.1:7447"])

    def read(key):
        return json.loads(conf.get_json(key))

    assert read("scouting/multicast/enabled") is False
    assert read("listen/endpoints") == ["tcp/127.0.0.1:0"]
    assert read("connect/endpoints") == ["tcp/127.0.0.1:7447"]
    assert read("mode") == "peer"


def test_bad_mode_and_config_file_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="mode"):
        bus.config("satellite")
    bad = tmp_path / "z.json5"
    bad.write_text("{ mode: ")
    with pytest.raises(ConfigError, match="bad zenoh configuration"):
        bus.config("peer", file=bad)
    with pytest.raises(ConfigError, match="no such file"):
        bus.config("peer", file=tmp_path / "missing.json5")
