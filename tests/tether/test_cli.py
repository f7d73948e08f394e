import json

from typer.testing import CliRunner

from tether.cli import app

runner = CliRunner()


def test_bad_scenario_file_names_the_field(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # (a short path: an error line is clipped at 240 characters)
    bad = tmp_path / "bad.toml"
    bad.write_text('dim = 2\npositions = [[0.0, 0.0], [5.0, 0.0]]\n[params]\nd0 = "far"\n')
    result = runner.invoke(app, ["sim", "bad.toml", "--ticks", "2"])
    assert result.exit_code == 1
    assert "params.d0" in result.output and "bad.toml:" in result.output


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


def test_every_override_is_checked_before_anything_starts(tmp_path):
    cases = [
        (["run", "paper", "--ticks", "-5"], "ticks"),
        (["sim", "paper", "--ticks", "-5"], "ticks"),
        (["sim", "paper", "--seed", "-1"], "--seed"),
        (["run", "paper", "--deadline", "0"], "--deadline"),
        (["run", "paper", "--deadline", "-1"], "--deadline"),
        (["run", "paper", "--agents", "1000"], "--agents"),
        (["run", "paper", "--out", str(tmp_path / "x" / "x.json")], "--out"),
        (["run", "paper", "--out", str(tmp_path / "a.mcap"), "--summary", str(tmp_path / "a.mcap")], "--summary"),
        (["world", "paper", "--run", "bad/name"], "--run"),
        (["agent", "--run", "ok", "--id", "a b"], "--id"),
        (["monitor", "--every", "0"], "--every"),
        (["agent", "--zenoh-config", str(tmp_path / "missing.json5")], "missing.json5"),
        (["inspect", str(tmp_path / "x.mcap"), "--compare", str(tmp_path / "y.mcap")], "--plots"),
        (["check", "paper", "--ticks", "99999999999999999999999"], "ticks"),
    ]
    for args, named in cases:
        result = runner.invoke(app, args)
        assert result.exit_code == 1, (args, result.output)
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and named in lines[0], (args, result.output)
    assert not (tmp_path / "x").exists()


def test_check_validates_without_running():
    result = runner.invoke(app, ["check", "paper", "--bound", "safe"])
    assert result.exit_code == 0 and result.output.startswith("ok: paper: 2D, 32 robots, 167 links")
    assert "bound safe" in result.output


def test_version_and_help():
    from tether import __version__

    assert runner.invoke(app, ["--version"]).output.strip() == f"tether {__version__}"
    shown = runner.invoke(app, ["run", "--help"]).output
    assert "--noise-seed" in shown and "<bool>" not in shown


def test_inspect_of_a_file_that_is_no_log_is_an_error(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_bytes(bytes(100))
    result = runner.invoke(app, ["inspect", str(bad)])
    assert result.exit_code == 1 and "not an MCAP file" in result.output


def one_line_error(args: list[str], named: str) -> str:
    result = runner.invoke(app, args)
    assert result.exit_code == 1, (args[:4], result.output[-2000:])
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and named in lines[0], (args[:4], result.output[-2000:])
    return lines[0]


def test_every_path_run_writes_is_checked_before_anything_starts(tmp_path):
    """A folder the file system refuses files in (/sys takes none, root or not), a folder under a
    file, the processes' logs folder taken by a file: one line naming the option, and no process
    started (no logs folder made)."""
    (tmp_path / "file").write_text("")
    (tmp_path / "c.logs").write_text("")
    ok = str(tmp_path / "a.mcap")
    cases = [
        (["--out", "/sys/x.mcap"], "--out"),
        (["--out", "/proc/x/x.mcap"], "--out"),
        (["--out", ok, "--summary", "/sys/x.json"], "--summary"),
        (["--out", str(tmp_path / "file" / "x.mcap")], "--out"),
        (["--out", str(tmp_path / "c.mcap")], "c.logs is a file"),
    ]
    for extra, named in cases:
        one_line_error(["run", "paper", "--ticks", "5", *extra], named)
    assert not (tmp_path / "a.logs").exists()


def test_a_bad_endpoint_is_refused_before_any_process_starts(tmp_path):
    out = tmp_path / "x.mcap"
    for bad, said in [
        ("garbage", "PROTO/HOST:PORT"),
        ("tcp/127.0.0.1", "PROTO/HOST:PORT"),
        ("serial/ttyS0:1", "PROTO/HOST:PORT"),
        ("tcp/127.0.0.1:0", "[1, 65535]"),
        ("tcp/127.0.0.1:70000", "[1, 65535]"),
        ("tcp/no-such-host.invalid:7447", "does not resolve"),
    ]:
        assert said in one_line_error(["run", "paper", "--out", str(out), "--endpoint", bad], "--endpoint")
    assert not (tmp_path / "x.logs").exists()


def test_an_error_is_one_short_line_whatever_the_size_of_its_input(tmp_path):
    huge = "x" * 20_000
    cases = [
        (["run", huge], "scenario"),
        (["check", huge + ".toml"], "cannot read"),
        (["run", "paper", "--run", huge], "--run"),
        (["run", "paper", "--endpoint", huge], "--endpoint"),
        (["run", "paper", "--live", huge], "--live"),
        (["agent", "--robots", "0-1," + huge], "--robots"),
        (["run", "paper", "--out", str(tmp_path / (huge + ".json"))], "--out"),
    ]
    for args, named in cases:
        assert len(one_line_error(args, named)) <= 300


def test_shown_keeps_head_and_tail_of_a_long_input():
    from tether.errors import brief, shown

    assert shown("short") == "short" and shown("a\nb") == "a b"
    long = "a" * 50 + "b" * 1000 + "c" * 50
    cut = shown(long)
    assert len(cut) <= 62 and cut.startswith("aaaa") and cut.endswith("cccc") and "more" in cut
    assert brief("line\n" * 1000).count("\n") == 0 and len(brief("y" * 10_000)) <= 242
    assert brief("first\n" + "z" * 1000, lines=True).splitlines()[0] == "first"


def test_progress_is_a_line_in_place_on_a_terminal_and_plain_lines_every_few_seconds_in_a_log():
    import io

    from tether.cli.common import Progress

    log = io.StringIO()
    shown = Progress(log, every=3600.0)
    for tick in range(1, 151):
        shown(tick, 150, 100.0)
    shown.end()
    assert log.getvalue() == "  tick 1/150  100.0 ticks/s\n  tick 150/150  100.0 ticks/s\n"  # the first, the last
    every = Progress(io.StringIO(), every=0.0)
    for tick in range(3):
        every(tick, 10, 1.0)
    assert every.stream.getvalue().count("\n") == 3 and "\r" not in every.stream.getvalue()
    terminal = io.StringIO()
    shown = Progress(terminal, terminal=True)
    for tick in range(1, 151):
        shown(tick, 150, 100.0)
    shown.end()
    assert terminal.getvalue().count("\r") == 150 and terminal.getvalue().count("\n") == 1


def test_a_zenoh_error_is_shown_without_its_rust_source_locations():
    from tether.errors import brief

    zenoh = (
        "cannot open zenoh session: Can not create a new TCP listener bound to tcp/127.0.0.1:1: "
        "[127.0.0.1:1: Address already in use (os error 98)] at /root/.cargo/git/checkouts/zenoh-9c599d5ef3e0480e/"
        "cc83980/io/zenoh-links/zenoh-link-tcp/src/unicast.rs:338."
    )
    assert brief(zenoh).endswith("Address already in use (os error 98)]") and len(brief(zenoh)) < 160


def test_a_group_of_options_reaches_the_command_as_one_typed_object():
    """`grouped`: the group's options stand in its place on the command line, and the command gets
    the frozen dataclass built from them (a repeatable option as a tuple)."""
    import typer

    from tether.cli.common import Overrides, Zenoh, grouped

    got = []

    @grouped
    def command(name: str = typer.Argument("x"), over: Overrides = Overrides(), zenoh: Zenoh = Zenoh()):
        got.append((name, over, zenoh))

    one = typer.Typer()
    one.command()(command)
    result = runner.invoke(one, ["y", "--ticks", "3", "--law-set", "a=1", "--law-set", "b=2", "--listen", "tcp/x:1"])
    assert result.exit_code == 0, result.output
    assert got == [("y", Overrides(ticks=3, law_set=("a=1", "b=2")), Zenoh(listen=("tcp/x:1",)))]
    assert Overrides(ticks=3, law_set=("a=1",)).flags() == ("--ticks", "3", "--law-set", "a=1")
    shown = runner.invoke(one, ["--help"]).output
    assert shown.index("--ticks") < shown.index("--noise") < shown.index("--listen") < shown.index("--zenoh-config")
