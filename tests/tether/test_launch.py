import json

import pytest

from tether import bus
from tether.errors import ConfigError, RunError
from tether.launch import blocks, parse_robots, run_name


def test_blocks_cover_every_robot_once():
    for robots in (1, 5, 32, 1000):
        for parts in (1, 2, 3, 7):
            covered = [r for spec in blocks(robots, parts) for r in parse_robots(spec)]
            assert covered == list(range(robots))


def test_parse_robots_forms_and_errors():
    assert parse_robots("0-2,5,7-8") == [0, 1, 2, 5, 7, 8]
    for bad in ("a", "3-1", "1-", "-1"):
        with pytest.raises(RunError):
            parse_robots(bad)


def test_run_names_are_key_chunks():
    assert "/" not in run_name("examples/scenarios/x y.toml")


def test_config_is_hermetic_by_default():
    conf = bus.config("peer", ["tcp/127.0.0.1:0"], ["tcp/127.0.0.1:7447"])
    read = lambda key: json.loads(conf.get_json(key))  # noqa: E731
    assert read("scouting/multicast/enabled") is False
    assert read("listen/endpoints") == ["tcp/127.0.0.1:0"]
    assert read("connect/endpoints") == ["tcp/127.0.0.1:7447"]
    assert read("mode") == "peer"


def test_bad_mode_and_config_file_are_config_errors(tmp_path):
    with pytest.raises(ConfigError):
        bus.config("satellite")
    bad = tmp_path / "z.json5"
    bad.write_text("{ mode: ")
    with pytest.raises(ConfigError):
        bus.config("peer", file=bad)
