"""`tether check-law`, `tether laws`, `tether sweep`, and --law on sim and check."""

import csv
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tether import sweep
from tether.cli import app

runner = CliRunner()


@pytest.fixture(autouse=True)
def odd_laws(monkeypatch):
    """tests/law/odd_laws.py importable, as in the law tests."""
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "law"))


@pytest.mark.parametrize("name", ["rng", "corner", "strict", "safe", "corner-all", "odd_laws:centroid"])
def test_check_law_passes_tethers_own_modes_and_good_laws(name):
    result = runner.invoke(app, ["check-law", name])
    assert result.exit_code == 0, result.output
    assert result.output.count("  ok    ") >= 6 and "FAIL" not in result.output


@pytest.mark.parametrize(
    ("name", "line"),
    [
        ("odd_laws:east", "FAIL  no global frame: rotations: 2D"),
        ("odd_laws:first_row", "FAIL  rows of a reading in any order: "),
        ("odd_laws:nan_alone", "FAIL  finite steps of the right shape: "),
    ],
)
def test_check_law_fails_bad_laws_with_a_counterexample(name, line):
    result = runner.invoke(app, ["check-law", name])
    assert result.exit_code == 1
    assert line in result.output and f"error: law '{name}' fails" in result.output


def test_check_law_with_parameters_and_a_cap():
    result = runner.invoke(app, ["check-law", "odd_laws:centroid", "--law-set", "gain=0.2", "--dims", "3"])
    assert result.exit_code == 0 and "'gain': 0.2" in result.output and "speed cap 0.2" in result.output
    bad = runner.invoke(app, ["check-law", "odd_laws:centroid", "--law-set", "gain=-1"])
    assert bad.exit_code == 1 and "law.params" in bad.output and "gain must be > 0" in bad.output


def test_sim_and_check_take_a_law():
    result = runner.invoke(app, ["sim", "paper", "--ticks", "5", "--law", "odd_laws:centroid", "--law-set", "gain=0.2"])
    assert result.exit_code == 0 and "law                       odd_laws:centroid unversioned" in result.output
    checked = runner.invoke(app, ["check", "paper", "--law", "odd_laws:centroid"])
    assert "law odd_laws:centroid unversioned" in checked.output
    unknown = runner.invoke(app, ["sim", "paper", "--law", "nosuch"])
    assert unknown.exit_code == 1 and "law.name" in unknown.output and "no law 'nosuch'" in unknown.output


def test_a_sweep_resumes_where_it_stopped(tmp_path):
    out = tmp_path / "sw"
    first = sweep.jobs("paper", ["rng", "odd_laws:centroid"], [0], {"leader_speed": [0.05, 0.1]}, 6)
    rows = sweep.run(first, out, processes=1)
    assert len(rows) == 4 and {r["law"] for r in rows} == {"rng", "odd_laws:centroid"}
    assert all(r["ticks"] == 6 and r["leader_course"] > 0 for r in rows)
    seen = []
    more = sweep.jobs("paper", ["rng", "odd_laws:centroid"], [0, 1], {"leader_speed": [0.05, 0.1]}, 6)
    rows = sweep.run(more, out, processes=1, on_progress=lambda done, total, row: seen.append((done, row)))
    assert len(rows) == 8 and seen[0] == (4, None) and seen[-1][0] == 8  # the first four were skipped
    with (tmp_path / "sw.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 8
    assert len(json.loads((tmp_path / "sw.json").read_text())) == 8
    table = sweep.table(rows)
    assert {(r["law"], r["runs"]) for r in table} == {("rng", 2), ("odd_laws:centroid", 2)}
    sweep.plot(rows, tmp_path / "sw.png")
    assert (tmp_path / "sw.png").stat().st_size > 1000


@pytest.mark.process
def test_sweep_command_on_two_processes(tmp_path):
    out = tmp_path / "cmd"
    result = runner.invoke(
        app, ["sweep", "paper", "--laws", "rng,corner", "--seeds", "0-1", "--ticks", "5", "--out", str(out), "-j", "2"]
    )
    assert result.exit_code == 0, result.output
    assert "rng" in result.output and (tmp_path / "cmd.png").exists() and (tmp_path / "cmd.json").exists()
    bad = runner.invoke(app, ["sweep", "paper", "--laws", "rng,nosuch", "--out", str(tmp_path / "x")])
    assert bad.exit_code == 1 and "no law 'nosuch'" in bad.output and not (tmp_path / "x.csv").exists()


def test_a_run_that_fails_in_a_worker_comes_back_as_one_error():
    import pickle

    from tether.errors import RunError

    with pytest.raises(RunError) as caught:
        sweep.one(sweep.Job("paper", "nosuch", (), 0, 5))
    again = pickle.loads(pickle.dumps(caught.value))  # what a worker process hands back
    assert "sweep run nosuch {} seed 0" in str(again) and "no law 'nosuch'" in str(again)
