"""Scenarios: built-ins, TOML files, round trips, validation errors and the generators."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest

from tether import geometry
from tether.errors import SOURCE, ParamsError, ScenarioError, shown
from tether.params import Params
from tether.scenario import BUILTINS, Scenario, builtin, from_dict, lattice, load, resolve, scatter

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "examples" / "scenarios" / "small.toml"
SMALL_3D = ROOT / "examples" / "scenarios" / "small-3d.toml"

GOOD = """
name = "t"
dim = 2
ticks = 50
positions = [[0, 0], [10, 0], [20, 0]]

[params]
bound = "corner"

[leader]
index = 0
heading = 90
turns = [[5, 0.0], [9, [1, 1]]]
arena = [[-5, 30], [-5, 5]]
"""


def write(tmp_path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def same(a: Scenario, b: Scenario) -> bool:
    return json.dumps(a.to_dict()) == json.dumps(b.to_dict())


@pytest.mark.parametrize("name", BUILTINS)
def test_builtins_load_connected_and_round_trip(name):
    s = builtin(name)
    assert s.name == name and s.dim in (2, 3) and s.positions.shape == (s.robots, s.dim)
    assert geometry.is_connected(s.positions, s.params.d_max)
    rebuilt = from_dict(json.loads(json.dumps(s.to_dict())))
    assert same(s, rebuilt)
    assert np.array_equal(s.positions, rebuilt.positions)
    assert np.array_equal(s.heading, rebuilt.heading)


def test_to_dict_survives_msgpack():
    msgpack = pytest.importorskip("msgpack")
    s = builtin("paper-3d")
    assert same(s, from_dict(msgpack.unpackb(msgpack.packb(s.to_dict()))))


def test_paper_builtin_matches_the_paper():
    s = builtin("paper")
    assert (s.robots, s.dim, s.ticks, s.leader) == (32, 2, 4633, 31)
    assert abs(s.initial_links - 167) <= 3
    assert s.params.bound == "corner" and s.params.d_max == 13 and s.params.d0 == 8.5
    assert s.params.leader_speed > 0 and len(s.turns) >= 3 and s.arena.shape == (2, 2)
    assert np.all(s.arena[:, 0] <= s.positions.min(axis=0)) and np.all(s.positions.max(axis=0) <= s.arena[:, 1])


def test_paper_3d_and_deadlock_builtins():
    s = builtin("paper-3d")
    assert (s.robots, s.dim, s.leader) == (32, 3, 31) and abs(s.initial_links - 167) <= 3
    assert s.arena.shape == (3, 2) and all(h.shape == (3,) for _, h in s.turns)
    d = builtin("deadlock")
    assert d.leader is None and d.params.bound == "strict" and d.robots == 16


def test_builtin_overrides():
    s = builtin("paper", seed=3, ticks=10, d0=8.0, params={"gain": 0.05}, leader=None)
    assert (s.seed, s.ticks, s.params.d0, s.params.gain, s.leader, s.turns, s.arena) == (
        3,
        10,
        8.0,
        0.05,
        None,
        (),
        None,
    )
    assert builtin("paper", robots=40, links=200).initial_links == pytest.approx(200, abs=3)
    assert builtin("paper", heading=90.0).heading == pytest.approx([0, 1])
    with pytest.raises(ScenarioError) as e:
        builtin("paper", wings=2)
    assert e.value.field == "wings"
    with pytest.raises(ScenarioError) as e:
        builtin("nope")
    assert e.value.field == "name"


def test_large_ten_thousand_is_fast_and_connected():
    start = time.perf_counter()
    s = builtin("large", robots=10000)
    seconds = time.perf_counter() - start
    assert s.robots == 10000 and geometry.is_connected(s.positions, s.params.d_max)
    assert abs(s.initial_links - round(10000 * 167 / 32)) <= 3
    assert seconds < 5, seconds


def test_resolve_name_or_path():
    assert resolve("deadlock").name == "deadlock"
    assert resolve(str(SMALL)).name == "small"
    assert resolve(SMALL, ticks=3, seed=9).ticks == 3
    with pytest.raises(ScenarioError) as e:
        resolve("no-such-thing")
    assert e.value.field == "scenario"


def test_example_files_load():
    s = load(SMALL)
    assert (s.name, s.dim, s.robots, s.leader) == ("small", 2, 8, None)
    t = load(SMALL_3D)
    assert (t.dim, t.robots, t.leader) == (3, 8, 7)
    assert np.linalg.norm(t.heading) == pytest.approx(1.0)
    assert [tick for tick, _ in t.turns] == [150, 300]


def test_toml_round_trip(tmp_path):
    s = load(write(tmp_path, GOOD))
    assert s.heading == pytest.approx([0, 1]) and s.turns[1][1] == pytest.approx([math.sqrt(0.5)] * 2)
    again = from_dict(s.to_dict())
    assert same(s, again) and again.turns[1][1].tolist() == s.turns[1][1].tolist()
    for path in (SMALL, SMALL_3D):
        s = load(path)
        assert same(s, from_dict(json.loads(json.dumps(s.to_dict()))))


def test_generated_file_is_deterministic(tmp_path):
    text = 'seed = {seed}\n[generator]\nkind = "scatter"\nrobots = 20\nlinks = 60\n'
    a = load(write(tmp_path, text.format(seed=1), "a.toml"))
    b = load(write(tmp_path, text.format(seed=1), "b.toml"))
    c = load(write(tmp_path, text.format(seed=2), "c.toml"))
    assert np.array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, c.positions)


BAD = [
    ("unknown top-level key", 'colour = "red"\n' + GOOD, "colour"),
    ("unknown leader key", GOOD + "speed = 3\n", "leader.speed"),
    ("unknown params key", GOOD.replace('bound = "corner"', "wings = 2"), "params.wings"),
    ("wrong type", GOOD.replace("ticks = 50", 'ticks = "fifty"'), "ticks"),
    ("wrong type in positions", GOOD.replace("[10, 0]", '[10, "x"]'), "positions[1][1]"),
    ("disconnected", GOOD.replace("[20, 0]", "[40, 0]").replace("[-5, 30]", "[-5, 50]"), "positions"),
    ("leader index too big", GOOD.replace("index = 0", "index = 3"), "leader.index"),
    ("leader index too negative", GOOD.replace("index = 0", "index = -4"), "leader.index"),
    ("turns not increasing", GOOD.replace("[9, [1, 1]]", "[5, [1, 1]]"), "leader.turns[1]"),
    ("negative turn tick", GOOD.replace("[5, 0.0]", "[-1, 0.0]"), "leader.turns[0].tick"),
    ("positions width", GOOD.replace("[10, 0]", "[10, 0, 0]"), "positions[1]"),
    ("bad dim", GOOD.replace("dim = 2", "dim = 4"), "dim"),
    ("bad params value", GOOD.replace('bound = "corner"', "d0 = 20.0"), "params.d0"),
    ("bad params type", GOOD.replace('bound = "corner"', 'd_max = "far"'), "params.d_max"),
    ("bad bound", GOOD.replace('"corner"', '"loose"'), "params.bound"),
    ("arena misses leader", GOOD.replace("[-5, 30]", "[5, 30]"), "leader.arena"),
    ("arena min >= max", GOOD.replace("[-5, 5]", "[5, -5]"), "leader.arena[1]"),
    ("zero heading", GOOD.replace("heading = 90", "heading = [0, 0]"), "leader.heading"),
    (
        "3D angle heading",
        GOOD.replace("dim = 2", "dim = 3").replace("[0, 0], [10, 0], [20, 0]", "[0, 0, 0], [10, 0, 0], [20, 0, 0]"),
        "leader.heading",
    ),
    ("both positions and generator", GOOD + '[generator]\nkind = "lattice"\nrows = 2\ncols = 2\n', "positions"),
    ("unknown generator kind", 'dim = 2\n[generator]\nkind = "spiral"\n', "generator.kind"),
    ("generator bad links", '[generator]\nkind = "scatter"\nrobots = 10\nlinks = 3\n', "generator.links"),
    ("generator missing links", '[generator]\nkind = "scatter"\nrobots = 10\n', "generator.links"),
    ("generator unknown key", '[generator]\nkind = "lattice"\nrows = 2\ncols = 2\nlinks = 3\n', "generator.links"),
    ("bad body frames", 'body_frames = "tilted"\npositions = [[0, 0]]\n', "body_frames"),
    ("negative seed", "seed = -1\npositions = [[0, 0]]\n", "seed"),
    ("coincident robots", "positions = [[0, 0], [0, 0]]\n", "positions[1]"),
    ("turns without leader", "positions = [[0, 0]]\n[leader]\nturns = [[1, 0.0]]\n", "leader.turns"),
    ("bad name", 'name = "a b"\npositions = [[0, 0]]\n', "name"),
    ("not toml", "positions = [[0, 0]\n", "file"),
]


@pytest.mark.parametrize("case,text,field", BAD, ids=[c for c, _, _ in BAD])
def test_malformed_files_name_the_field(tmp_path, case, text, field):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as e:
        load(path)
    assert e.value.field == field, str(e.value)
    assert e.value.source == str(path)
    assert field in str(e.value) and shown(str(path), SOURCE) in str(e.value)  # a long path shortened


def test_params_errors_keep_their_class(tmp_path):
    with pytest.raises(ParamsError):
        load(write(tmp_path, GOOD.replace('bound = "corner"', "gain = -1")))


def test_disconnected_message_counts_components(tmp_path):
    with pytest.raises(ScenarioError, match="3 robots form 2 components"):
        load(write(tmp_path, "positions = [[0, 0], [10, 0], [40, 0]]\n"))


def test_missing_file():
    with pytest.raises(ScenarioError) as e:
        load("/nonexistent/x.toml")
    assert e.value.field == "file"


def test_dataclass_validates_directly():
    with pytest.raises(ScenarioError) as e:
        Scenario("x", 2, Params(), np.zeros((2, 3)))
    assert e.value.field == "positions[0]"
    s = Scenario("x", 2, Params(), [[0, 0], [5, 0]], leader=-1, heading=[0, 2])
    assert s.leader == 1 and s.heading.tolist() == [0, 1] and not s.positions.flags.writeable


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("robots,links", [(32, 167), (60, 200), (200, 1000), (40, 45)])
def test_scatter_hits_target_and_is_connected(dim, robots, links):
    positions = scatter(robots, links, dim, 13.0, seed=4)
    assert positions.shape == (robots, dim)
    assert geometry.is_connected(positions, 13.0)
    assert abs(len(geometry.links(positions, 13.0)) - links) <= 3


def test_scatter_determinism_box_and_center():
    a = scatter(50, 200, 2, 13.0, seed=1)
    assert np.array_equal(a, scatter(50, 200, 2, 13.0, seed=1))
    assert not np.array_equal(a, scatter(50, 200, 2, 13.0, seed=2))
    wide = scatter(80, 300, 2, 13.0, seed=1, box=[4, 1], center=[100, -50])
    extent = np.ptp(wide, axis=0)
    assert extent[0] > 2.5 * extent[1]
    assert np.abs(wide.mean(axis=0) - [100, -50]).max() < 0.25 * extent[0]


@pytest.mark.parametrize("rows,cols,layers", [(4, 4, None), (5, 7, None), (3, 3, 3)])
def test_lattice_neighbours_are_exactly_d_m(rows, cols, layers):
    d_m = Params().d_m
    positions = lattice(rows, cols, d_m, layers)
    pairs = geometry.links(positions, Params().d_max)
    gaps = np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1)
    assert len(pairs) > 0 and np.allclose(gaps, d_m, rtol=1e-14, atol=0)
    assert geometry.is_connected(positions, Params().d_max)
    if layers is None:
        assert len(pairs) == rows * (cols - 1) + (rows - 1) * (2 * cols - 1)


def test_deadlock_is_a_unit_lattice():
    s = builtin("deadlock")
    pairs = geometry.links(s.positions, s.params.d_max)
    gaps = np.linalg.norm(s.positions[pairs[:, 0]] - s.positions[pairs[:, 1]], axis=1)
    assert np.allclose(gaps, s.params.d_m, rtol=1e-14, atol=0)


def test_every_toml_example_in_the_docs_loads(tmp_path):
    import re

    blocks = re.findall(r"```toml\n(.*?)```", (ROOT / "docs" / "scenarios.md").read_text(), re.S)
    assert len(blocks) >= 6
    for i, block in enumerate(blocks):
        s = load(write(tmp_path, block, f"doc{i}.toml"))
        assert geometry.is_connected(s.positions, s.params.d_max)


@pytest.mark.parametrize(
    "target, problem",
    [
        ("[1.0, 2.0, 3.0]", "leader.target.*is 2 numbers"),
        ("[nan, 0.0]", "leader.target.*finite"),
        ("[500.0, 0.0]", "leader.target.*outside the arena"),
    ],
)
def test_a_bad_target_names_the_field(tmp_path, target, problem):
    path = tmp_path / "bad.toml"
    path.write_text(
        "positions = [[0.0, 0.0], [5.0, 0.0]]\n[leader]\nindex = 0\narena = [[-50.0, 50.0], [-50.0, 50.0]]\n"
        f"target = {target}\n"
    )
    with pytest.raises(ScenarioError, match=problem):
        load(path)


def test_targets_round_trip_and_need_a_leader():
    s = builtin("paper", target=[20.0, 15.0], reach=3.0, targets=[[100, [0.0, 0.0]], [200, [10.0, 10.0]]])
    assert s.target.tolist() == [20.0, 15.0] and s.reach == 3.0 and [t for t, _ in s.targets] == [100, 200]
    again = from_dict(s.to_dict())
    assert again.target.tolist() == s.target.tolist() and again.targets[1][1].tolist() == [10.0, 10.0]
    with pytest.raises(ScenarioError, match=r"leader\.targets"):
        builtin("paper", targets=[[5, [0.0, 0.0]], [5, [1.0, 1.0]]])
    with pytest.raises(ScenarioError, match=r"leader\.target.*needs a leader"):
        builtin("deadlock", target=[1.0, 1.0])


@pytest.mark.parametrize("dim", [2, 3])
def test_a_few_points_tree_and_distances_are_scipy_s(dim, monkeypatch):
    """Up to generators.FEW points the scatter's spanning tree and pair distances come from every
    pair, without scipy: the same parents and the same floats as scipy's k-d tree and MST."""
    from tether.scenario import generators

    for seed in range(40):
        points = np.random.default_rng(seed).random((int(np.random.default_rng(seed).integers(2, 129)), dim))
        wanted = min(len(points) * (len(points) - 1) // 2, 60)
        few = generators.spanning_tree(points), generators._pair_distances(points, wanted)
        with monkeypatch.context() as patch:
            patch.setattr(generators, "FEW", 0)  # scipy's path, as for a large scatter
            assert np.array_equal(generators.spanning_tree(points), few[0])
            assert np.array_equal(generators._pair_distances(points, wanted), few[1])
