import json

from typer.testing import CliRunner

from tether.cli import app

runner = CliRunner()


def test_bad_scenario_file_names_the_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('dim = 2\npositions = [[0.0, 0.0], [5.0, 0.0]]\n[params]\nd0 = "far"\n')
    result = runner.invoke(app, ["sim", str(bad), "--ticks", "2"])
    assert result.exit_code == 1
    assert "params.d0" in result.output and str(bad) in result.output


def test_unknown_builtin_is_a_clear_error():
    result = runner.invoke(app, ["sim", "nope"])
    assert result.exit_code == 1 and "'nope' is neither a built-in" in result.output


def test_bad_override_names_the_field():
    result = runner.invoke(app, ["sim", "deadlock", "--bound", "loose"])
    assert result.exit_code == 1 and "params.bound" in result.output


def test_sim_writes_a_summary_with_the_link_curve(tmp_path):
    out = tmp_path / "s.json"
    result = runner.invoke(app, ["sim", "deadlock", "--ticks", "5", "--summary", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["links"] == [33] * 6 and data["robots"] == 16


def test_scenarios_lists_the_builtins():
    result = runner.invoke(app, ["scenarios"])
    assert result.exit_code == 0
    for name in ("paper", "deadlock", "paper-3d", "large"):
        assert name in result.output


def test_bad_robot_ranges_are_rejected():
    result = runner.invoke(app, ["agent", "--robots", "5-2", "--info-timeout", "0.1"])
    assert result.exit_code == 1 and "end before start" in result.output


def test_the_command_runs_openblas_on_one_thread_unless_told_otherwise():
    """OpenBLAS starts its worker threads as numpy loads: the process's own thread count shows them."""
    import os
    import subprocess
    import sys

    probe = (
        "import tether.cli, numpy, os; print(os.environ['OPENBLAS_NUM_THREADS'], len(os.listdir('/proc/self/task')))"
    )
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}

    def threads(**extra) -> str:
        return subprocess.run(
            [sys.executable, "-c", probe], env={**env, **extra}, capture_output=True, text=True, check=True
        ).stdout.strip()

    assert threads() == "1 1"
    assert threads(OPENBLAS_NUM_THREADS="2") == "2 2"
