"""Plug-in laws over the bus: a law that misbehaves holds its robots and the run goes on; a
third-party law installed with pip runs over the bus as in process; an agent with another law
refuses to join."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, messages, positions, spawn, tether

pytestmark = pytest.mark.process

LAWS = ROOT / "tests" / "law"  # odd_laws.py


def test_a_law_that_raises_returns_nan_or_sleeps_past_the_deadline_holds_its_robots(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(LAWS))
    out, summary = tmp_path / "chaos.mcap", tmp_path / "chaos.json"
    proc = tether(
        "run", "paper", "--law", "odd_laws:chaos", "--agents", 2, "--ticks", 30, "--deadline", 2.0,
        "--run", "chaos", "--out", out, "--summary", summary, "--quiet",
    )  # fmt: skip
    result = json.loads(summary.read_text())
    assert result["phase"] == "done" and result["ticks"] == 30 and result["states_recorded"] == 31
    faults = result["law_faults"]
    assert set(faults) == {"raised", "non_finite", "deadline", "wrong_shape"}, faults
    assert all(n >= 1 for n in faults.values())  # robot-steps held (a tick's batch may come in parts)
    assert faults["non_finite"] <= 2 <= faults["raised"] <= 32 and faults["wrong_shape"] <= 32
    assert result["law"]["name"] == "odd_laws:chaos" and "law_faults" in proc.stdout
    assert result["violations"] == 0 and "over_eq3" in result
    held = sum(int(np.sum(np.asarray(c.lengths) == 0.0)) for c in messages(out, "/robots/commands"))
    assert held >= sum(faults.values())  # each held robot sent a zero step


def _install(folder):
    pip = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "-e", str(folder)]
    done = subprocess.run(pip, capture_output=True, text=True, timeout=180)
    if done.returncode != 0:  # offline, without wheel: the venv's own setuptools
        done = subprocess.run([*pip, "--no-build-isolation"], capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]


@pytest.fixture(scope="module")
def examples():
    """Both example laws, installed with pip from their folders."""
    for name in ("ando", "gradient"):
        _install(ROOT / "examples" / "laws" / name)


@pytest.mark.parametrize("name", ["ando", "gradient"])
def test_the_examples_pass_their_own_tests(examples, name):
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(ROOT / "examples" / "laws" / name)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT / "examples" / "laws" / name,
    )
    assert done.returncode == 0, done.stdout[-3000:]
    listed = tether("laws").stdout
    assert f"  {name} " in listed and "1.0.0" in listed
    checked = tether("check-law", name).stdout  # exit 0: every property holds
    assert "FAIL" not in checked and checked.count("  ok    ") >= 6


def test_a_pip_installed_law_runs_over_the_bus_as_in_process(tmp_path, examples):
    out = tmp_path / "ando.mcap"
    tether(
        "run",
        "paper",
        "--law",
        "ando",
        "--agents",
        2,
        "--ticks",
        25,
        "--deadline",
        10,
        "--run",
        "ando2",
        "--out",
        out,
        "--quiet",
    )  # fmt: skip  (a deadline a loaded machine meets: a late law would hold its robots)
    assert json.loads(out.with_suffix(".json").read_text())["law_faults"] == {}
    logged, ticks = positions(out)
    assert ticks == list(range(26))
    reference = tmp_path / "reference.npy"
    script = (
        "import numpy as np; from tether.scenario import resolve; from tether.sim import simulate; "
        f"np.save({str(reference)!r}, simulate(resolve('paper', law='ando'), ticks=25, keep_positions=True).positions)"
    )
    subprocess.run([sys.executable, "-c", script], check=True, timeout=120, cwd=ROOT)
    np.testing.assert_array_equal(logged, np.load(reference))
    assert np.abs(logged[-1] - logged[0]).max() > 0.1
    run = json.loads(_metadata(out)["run"]["law"])
    assert run["name"] == "ando" and run["version"] == "1.0.0" and run["params"] == {"visibility": 0.0, "speed": 0.0}


def _metadata(path):
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}


def test_an_agent_with_another_law_refuses_to_join(tmp_path):
    from tether.launch import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    world = spawn("world", "paper", "--run", "otherlaw", "--ticks", 5, "--listen", endpoint, log=tmp_path / "w.log")
    try:
        proc = tether(
            "agent", "--run", "otherlaw", "--connect", endpoint, "--law", "rng", check=False, timeout=90
        )  # fmt: skip
    finally:
        world.kill()
        world.wait()
    assert proc.returncode == 1
    last = proc.stderr.strip().splitlines()[-1]
    assert last == "error: run 'otherlaw' steers with law 'corner', not 'rng': this agent does not join", last
