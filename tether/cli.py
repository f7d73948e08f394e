"""The `tether` command: a thin typer layer that parses, calls one function, and turns
TetherError into a clear message and exit code 1."""

from __future__ import annotations

import json
import logging
import sys
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path

import typer

import tether.blas  # noqa: F401 (first: it sets OpenBLAS's threads before numpy loads)
from tether.errors import TetherError

app = typer.Typer(
    add_completion=False, no_args_is_help=True, help="Connectivity-preserving robot swarms over Eclipse Zenoh."
)

SCENARIO = typer.Argument("paper", help="A built-in scenario name or a TOML file.")
RUN = typer.Option("tether", "--run", help="Run name: the second chunk of every key (tether/<run>/...).")
LISTEN = typer.Option([], "--listen", help="Zenoh endpoint to listen on (repeatable), e.g. tcp/0.0.0.0:7447.")
CONNECT = typer.Option([], "--connect", help="Zenoh endpoint to connect to (repeatable).")
MODE = typer.Option("peer", "--mode", help="Zenoh mode: peer, client or router.")
ZCONF = typer.Option(None, "--zenoh-config", help="A zenoh json5 config file; --mode/--listen/--connect override it.")
TICKS = typer.Option(None, "--ticks", help="Ticks to run (default: the scenario's).")
SEED = typer.Option(None, "--seed", help="Seed of generators, body frames and noise (default: the scenario's).")
ROBOTS_N = typer.Option(None, "--robots", help="Robot count, for generated scenarios such as `large`.")
BOUND = typer.Option(None, "--bound", help="Override the bound mode: strict, corner, corner-all or safe.")
COST = typer.Option(None, "--cost", help="Override the cost: gradient, exact or farthest.")
NOISE = typer.Option(None, "--noise", help="Override the realised sensing errors: uniform, extreme or none.")
VERBOSE = typer.Option(False, "--verbose", "-v", help="Log debug detail.")
MIRROR = typer.Option(
    True, "--mirror/--no-mirror", help="Record every robot's reading and command (/robots/readings, /robots/commands)."
)
EVERY = typer.Option(
    1,
    "--every",
    min=1,
    help="Record the robots' readings and commands and /scene on every N-th tick only "
    "(/world/state and /monitor/connectivity: always every tick).",
)
RANGES = typer.Option(False, "--ranges/--no-ranges", help="Draw each robot's sensing range on /scene.")
LAMBDA2_EVERY = typer.Option(
    0,
    "--lambda2-every",
    min=0,
    help="Compute λ2 on every N-th tick (0: every tick up to 128 robots, every 10th above).",
)


@contextmanager
def clean_errors():
    try:
        yield
    except TetherError as exc:
        typer.secho(f"error: {exc}", fg=typer.colors.RED, err=True)
        raise typer.Exit(1) from None


def logs(verbose: bool) -> None:
    logging.basicConfig(
        level=logging.DEBUG if verbose else logging.INFO,
        stream=sys.stderr,
        format="%(asctime)s %(name)s %(levelname)s %(message)s",
    )


def zenoh_config(mode: str, listen: list[str], connect: list[str], file: Path | None):
    from tether import bus

    return bus.config(mode, listen, connect, file)


def overrides(robots: int | None, bound: str | None, cost: str | None, noise: str | None = None) -> dict:
    given = {"robots": robots, "bound": bound, "cost": cost, "noise": noise}
    return {k: v for k, v in given.items() if v is not None}


def load(scenario: str, changes: dict):
    from tether.scenario import resolve

    return resolve(scenario, **changes)


def as_flags(changes: dict) -> tuple[str, ...]:
    return tuple(part for k, v in changes.items() for part in (f"--{k}", str(v)))


def progress_bar(tick: int, ticks: int, rate: float) -> None:
    width = 30
    done = int(width * tick / max(ticks, 1))
    sys.stderr.write(f"\r  [{'#' * done}{'.' * (width - done)}] tick {tick}/{ticks}  {rate:7.1f} ticks/s")
    sys.stderr.flush()


@app.command()
def run(
    scenario: str = SCENARIO,
    agents: int = typer.Option(2, "--agents", "-k", min=1, help="Agent processes."),
    ticks: int | None = TICKS,
    seed: int | None = SEED,
    robots: int | None = ROBOTS_N,
    bound: str | None = BOUND,
    cost: str | None = COST,
    noise: str | None = NOISE,
    out: Path = typer.Option(Path("runs/run.mcap"), "--out", help="MCAP log to write."),
    summary: Path | None = typer.Option(None, "--summary", help="Summary JSON (default: beside --out)."),
    endpoint: str | None = typer.Option(None, "--endpoint", help="Where the world listens, e.g. tcp/127.0.0.1:7447."),
    deadline: float = typer.Option(1.0, "--deadline", help="Seconds a tick waits for its commands."),
    run_name: str | None = typer.Option(None, "--run", help="Run name (default: scenario-pid)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress line."),
    mirror: bool = MIRROR,
    every: int = EVERY,
    ranges: bool = RANGES,
    lambda2_every: int = LAMBDA2_EVERY,
):
    """Run world, agents and monitor as separate processes on loopback, end to end."""
    from tether import launch

    with clean_errors():
        changes = overrides(robots, bound, cost, noise)
        loaded = load(scenario, changes)
        plan = launch.Plan(
            scenario,
            agents,
            ticks,
            seed,
            out,
            summary,
            endpoint,
            deadline,
            run=run_name,
            scenario_args=as_flags(changes),
            mirror=mirror,
            every=every,
            ranges=ranges,
            lambda2_every=lambda2_every,
        )
        typer.echo(f"tether run: {loaded.name}, {loaded.robots} robots, {agents} agent processes -> {out}", err=True)
        result = launch.run(plan, loaded.robots, None if quiet else progress_bar)
        if not quiet:
            sys.stderr.write("\n")
        typer.echo(summary_text(result, AUDIT))


AUDIT = ("violations", "unaudited")


def summary_text(result: dict, extra: tuple[str, ...] = ()) -> str:
    recorded = ("recorded_ticks_per_second",) if "recorded_ticks_per_second" in result else ()  # the monitor's
    keys = (
        "robots",
        "ticks",
        "links_initial",
        "links_final",
        "link_breaks",
        "disconnected_ticks",
        "held_steps",
        "rejected_messages",
        *extra,
        "wall_seconds",
        "ticks_per_second",
        *recorded,
        "mcap",
    )
    return "\n".join(f"  {k:<25} {result.get(k)}" for k in keys)


@app.command()
def world(
    scenario: str = SCENARIO,
    run_name: str = RUN,
    ticks: int | None = TICKS,
    seed: int | None = SEED,
    robots: int | None = ROBOTS_N,
    bound: str | None = BOUND,
    cost: str | None = COST,
    noise: str | None = NOISE,
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    mode: str = MODE,
    zenoh_config_file: Path | None = ZCONF,
    deadline: float = typer.Option(1.0, "--deadline", help="Seconds a tick waits for its commands."),
    start_timeout: float = typer.Option(30.0, "--start-timeout", help="Seconds to wait for every robot's controller."),
    monitors: int = typer.Option(0, "--monitors", help="Monitors to wait for before tick 0."),
    progress: bool = typer.Option(False, "--progress", help="Print machine-readable progress lines."),
    summary: Path | None = typer.Option(
        None,
        "--summary",
        help="Write the final status (phase, ticks, seconds, held steps, rejections, per-stage profile) as JSON.",
    ),
    verbose: bool = VERBOSE,
):
    """The world alone: true positions, sensing, tick semantics."""
    from tether import bus
    from tether.world import node

    logs(verbose)
    bus.stop_on_sigterm()
    with clean_errors():
        loaded = load(scenario, overrides(robots, bound, cost, noise))
        conf = zenoh_config(mode, listen, connect, zenoh_config_file)

        def show(tick: int, total: int, rate: float) -> None:
            print(f"progress {tick} {total} {rate:.2f}", flush=True)

        final = node.main(
            conf,
            loaded,
            run_name,
            ticks,
            seed,
            node.Timing(deadline, start_timeout, monitors),
            show if progress else None,
        )
        logging.getLogger("tether.world").info(
            "run %s %s at tick %d (%s)", run_name, final.phase, final.tick, final.reason or "ok"
        )
        if summary is not None:
            summary.parent.mkdir(parents=True, exist_ok=True)
            rate = round(final.tick / final.seconds, 2) if final.seconds else None
            summary.write_text(
                json.dumps({"run": run_name, **asdict(final), "ticks_per_second": rate}, indent=2) + "\n"
            )
        if final.phase != "done":
            raise typer.Exit(2)


@app.command()
def agent(
    run_name: str = RUN,
    robots: str | None = typer.Option(None, "--robots", help="Robots to claim, e.g. 0-15,20 (default: all)."),
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    mode: str = MODE,
    zenoh_config_file: Path | None = ZCONF,
    agent_id: str | None = typer.Option(None, "--id", help="Agent id (default: from the zenoh session id)."),
    info_timeout: float = typer.Option(60.0, "--info-timeout", help="Seconds to wait for the world."),
    orphan_timeout: float = typer.Option(
        10.0, "--orphan-timeout", help="Seconds to wait for a vanished world to come back."
    ),
    verbose: bool = VERBOSE,
):
    """An agent alone: claims robots and steers them, each on its own readings."""
    from tether import bus, launch
    from tether.agents import node

    logs(verbose)
    bus.stop_on_sigterm()
    with clean_errors():
        wanted = launch.parse_robots(robots) if robots else None
        stats = node.main(
            zenoh_config(mode, listen, connect, zenoh_config_file),
            run_name,
            wanted,
            agent_id,
            info_timeout,
            orphan_timeout,
        )
        logging.getLogger("tether.agent").info(
            "agent %s done: %d readings, %d commands, rejected %s",
            stats.agent,
            stats.readings,
            stats.commands,
            stats.rejected,
        )


@app.command()
def monitor(
    run_name: str = RUN,
    out: Path = typer.Option(Path("runs/run.mcap"), "--out", help="MCAP log to write."),
    summary: Path | None = typer.Option(None, "--summary", help="Summary JSON to write."),
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    mode: str = MODE,
    zenoh_config_file: Path | None = ZCONF,
    info_timeout: float = typer.Option(60.0, "--info-timeout", help="Seconds to wait for the world."),
    mirror: bool = MIRROR,
    every: int = EVERY,
    ranges: bool = RANGES,
    lambda2_every: int = LAMBDA2_EVERY,
    orphan_timeout: float = typer.Option(
        10.0, "--orphan-timeout", help="Seconds to wait for a vanished world to come back."
    ),
    verbose: bool = VERBOSE,
):
    """The monitor alone: checks connectivity of every tick, audits every step, writes the MCAP log."""
    from tether import bus
    from tether.monitor.live import node

    logs(verbose)
    bus.stop_on_sigterm()
    with clean_errors():
        result = node.main(
            zenoh_config(mode, listen, connect, zenoh_config_file),
            run_name,
            out,
            summary,
            info_timeout,
            recording=node.Recording(mirror, every, ranges, lambda2_every),
            orphan_timeout=orphan_timeout,
        )
        typer.echo(summary_text(result, AUDIT))


@app.command()
def router(
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    zenoh_config_file: Path | None = ZCONF,
    verbose: bool = VERBOSE,
):
    """A zenoh router (a Python session in router mode) for agents and monitors on other hosts."""
    from tether import bus
    from tether import router as node

    logs(verbose)
    bus.stop_on_sigterm()
    with clean_errors():
        node.main(zenoh_config("router", listen or ["tcp/0.0.0.0:7447"], connect, zenoh_config_file))


@app.command()
def sim(
    scenario: str = SCENARIO,
    ticks: int | None = TICKS,
    seed: int | None = SEED,
    robots: int | None = ROBOTS_N,
    bound: str | None = BOUND,
    cost: str | None = COST,
    noise: str | None = NOISE,
    summary: Path | None = typer.Option(None, "--summary", help="Write the summary and link curve as JSON."),
):
    """The same scenario in one process, without the bus (the library's reference run)."""
    from tether.sim import simulate

    with clean_errors():
        result = simulate(load(scenario, overrides(robots, bound, cost, noise)), ticks, seed)
        data = {**result.summary(), "links": result.links}
        if summary is not None:
            summary.parent.mkdir(parents=True, exist_ok=True)
            summary.write_text(json.dumps(data) + "\n")
        typer.echo(summary_text(result.summary()))


@app.command()
def inspect(
    file: Path = typer.Argument(..., help="An MCAP log written by `tether run` or `tether monitor`."),
    plots: Path | None = typer.Option(None, "--plots", help="Write the paper's figures (PNG) into this folder."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
    compare: list[Path] = typer.Option(
        [], "--compare", help="Other logs to draw beside this one in fig6-compare.png (with --plots)."
    ),
):
    """Summarise a recorded run (also one cut short) and optionally plot Figs. 4-6 of the paper."""
    from tether.monitor.analysis import inspect as reader

    with clean_errors():
        summary, series = reader.read(file)
        if plots is not None:
            from tether.monitor.analysis import plots as figures

            summary["plots"] = [str(p) for p in figures.figures(series, summary, plots)]
            if compare:
                runs = [(label_of(summary), series)]
                for other in compare:
                    other_summary, other_series = reader.read(other)
                    runs.append((label_of(other_summary), other_series))
                summary["plots"].append(str(figures.compare(runs, plots, f"{summary.get('scenario')}: links by run")))
        typer.echo(json.dumps(summary, indent=2) if as_json else reader.text(summary))
        if plots is not None and not as_json:
            typer.echo("  plots: " + ", ".join(summary["plots"]))


def label_of(summary: dict) -> str:
    return f"{summary.get('bound') or summary.get('run')}: {summary.get('links_first')} → {summary.get('links_last')} links, {summary.get('link_breaks')} breaks"


@app.command()
def scenarios():
    """List the built-in scenarios."""
    from tether.scenario import BUILTINS, builtin

    with clean_errors():
        for name in BUILTINS:
            s = builtin(name)
            typer.echo(f"  {name:<10} {s.dim}D, {s.robots} robots, {s.ticks} ticks, bound {s.params.bound}")
