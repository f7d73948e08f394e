"""The one validation path of the command line: every bad value fails with one line naming it."""

from pathlib import Path

import pytest

from tether import options
from tether.errors import OptionError, ScenarioError


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"ticks": -5}, "ticks"),
        ({"ticks": 0}, "ticks"),
        ({"ticks": 2**63}, "ticks"),
        ({"seed": -1}, "seed"),
        ({"seed": 2**64}, "seed"),
        ({"bound": "loose"}, "params.bound"),
        ({"cost": "cheap"}, "params.cost"),
        ({"noise": "loud"}, "noise"),
    ],
)
def test_overrides_are_checked_as_the_scenario_s_own_fields(overrides, field):
    with pytest.raises(ScenarioError) as err:
        options.scenario("paper", **overrides)
    assert err.value.field == field


def test_a_file_s_huge_tick_count_is_refused_as_on_the_wire(tmp_path):
    path = tmp_path / "huge.toml"
    path.write_text("ticks = 99999999999999999999999\npositions = [[0.0, 0.0], [5.0, 0.0]]\n")
    with pytest.raises(ScenarioError, match=r"ticks.*<= 9223372036854775807"):
        options.scenario(str(path))


def test_numbers_and_names():
    assert options.count(3, "--agents", 1, 32) == 3
    for bad in (0, 33):
        with pytest.raises(OptionError, match="--agents"):
            options.count(bad, "--agents", 1, 32)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(OptionError, match="--deadline"):
            options.seconds(bad, "--deadline")
    for bad in ("bad/name", "", "x" * 65, "a*"):
        with pytest.raises(OptionError, match="--run"):
            options.name(bad)
    with pytest.raises(OptionError, match="--seed"):
        options.seed(-1, "--seed")
    assert options.deadline("none") == options.deadline("None") == options.deadline("inf") == float("inf")
    assert options.deadline("0.5") == 0.5
    for bad in ("0", "-1", "nan", "soon"):
        with pytest.raises(OptionError, match="--deadline"):
            options.deadline(bad)


def test_robot_ranges():
    assert options.indices("0-2,5,7-8") == [0, 1, 2, 5, 7, 8]
    for bad in ("a", "3-1", "1-", "-1", ",", "0-40"):
        with pytest.raises(OptionError, match="--robots"):
            options.indices(bad, total=32)


def test_outputs_never_overwrite_each_other(tmp_path):
    log = tmp_path / "a.mcap"
    options.outputs(out=log, summary=tmp_path / "a.json", plots=tmp_path / "figures")
    with pytest.raises(OptionError, match=r"--out.*\.mcap"):
        options.outputs(out=tmp_path / "x.json")
    with pytest.raises(OptionError, match=r"--summary.*also --out"):
        options.outputs(out=log, summary=log)
    (tmp_path / "figure.png").write_bytes(b"")
    with pytest.raises(OptionError, match=r"--plots.*is a file"):
        options.outputs(plots=tmp_path / "figure.png")
    with pytest.raises(OptionError, match=r"--summary.*is a folder"):
        options.outputs(summary=tmp_path)
    with pytest.raises(OptionError, match=r"--summary.*cannot write"):
        options.outputs(summary=Path("/proc/1/summary.json"))
