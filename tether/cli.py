"""The `tether` command: a thin typer layer. Each command parses, validates everything it was
given (tether.options) before anything starts, calls one function, and turns errors into a
clear one-line message and an exit code (README, "Errors and exit codes"):
0 done; 1 an error; 2 a usage error; 3 incomplete (aborted, recorded late, cut short);
128 + N interrupted by signal N."""

from __future__ import annotations

import json
import logging
import os
import sys
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path

import typer

import tether.blas  # noqa: F401 (first: it sets OpenBLAS's threads before numpy loads)
from tether import __version__
from tether.errors import Incomplete, Interrupted, TetherError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,
    help="Connectivity-preserving robot swarms over Eclipse Zenoh.",
)

SCENARIO = typer.Argument("paper", help="A built-in scenario name or a TOML file.")
RUN = typer.Option("tether", "--run", help="Run name: the second chunk of every key (tether/<run>/...).")
LISTEN = typer.Option([], "--listen", help="Zenoh endpoint to listen on (repeatable), e.g. tcp/0.0.0.0:7447.")
CONNECT = typer.Option([], "--connect", help="Zenoh endpoint to connect to (repeatable).")
MODE = typer.Option(None, "--mode", help="Zenoh mode: peer, client or router (default: the config file's, or peer).")
ZCONF = typer.Option(None, "--zenoh-config", help="A zenoh json5 config file; --mode/--listen/--connect override it.")
TICKS = typer.Option(None, "--ticks", help="Ticks to run (default: the scenario's).")
SEED = typer.Option(
    None,
    "--seed",
    help="The scenario's seed: its generated positions (if it has a [generator]), "
    "its robots' body frames and the sensing noise (default: the scenario's own).",
)
NOISE_SEED = typer.Option(
    None,
    "--noise-seed",
    help="Reseed the body frames and the sensing noise only, keeping the initial positions of the scenario's own seed.",
)
ROBOTS_N = typer.Option(None, "--robots", help="Robot count, for generated scenarios such as `large`.")
BOUND = typer.Option(None, "--bound", help="Override the bound mode: strict, corner, corner-all, safe or rng.")
COST = typer.Option(None, "--cost", help="Override the cost: gradient, exact or farthest.")
NOISE = typer.Option(None, "--noise", help="Override the realised sensing errors: uniform, extreme or none.")
DEADLINE = typer.Option(1.0, "--deadline", help="Seconds a tick waits for its commands.")
VERBOSE = typer.Option(False, "--verbose", "-v", help="Log debug detail.")
MIRROR = typer.Option(
    True, "--mirror/--no-mirror", help="Record every robot's reading and command (/robots/readings, /robots/commands)."
)
EVERY = typer.Option(
    1,
    "--every",
    help="Record the robots' readings and commands and /scene on every N-th tick only "
    "(/world/state and /monitor/connectivity: always every tick).",
)
RANGES = typer.Option(False, "--ranges/--no-ranges", help="Draw each robot's sensing range on /scene.")
LAMBDA2_EVERY = typer.Option(
    0, "--lambda2-every", help="Compute λ2 on every N-th tick (0: every tick up to 128 robots, every 10th above)."
)
LIVE = typer.Option(
    None,
    "--live",
    help="Serve the run live to Foxglove over its WebSocket protocol on [HOST:]PORT "
    "(Foxglove's default: 8765; the host is 127.0.0.1 unless given). Viewers may set the leader's "
    "target on /leader/target.",
)
REPLAY = typer.Option(
    None,
    "--replay-targets",
    help="Apply again, at the same ticks, the targets that the world "
    "of this MCAP log applied (a live run's, say): with the same scenario and options, the same "
    "trajectory, bit for bit.",
)
RESUME = typer.Option(
    None,
    "--resume",
    help="Continue the run of this MCAP log (a monitor's) from its last complete tick: its name, seed, "
    "scenario and parameters come from the log, its live targets are applied again. A SCENARIO or "
    "override given too must agree with the log's.",
)
INFO_TIMEOUT = typer.Option(60.0, "--info-timeout", help="Seconds to wait for the world.")
ORPHAN_TIMEOUT = typer.Option(10.0, "--orphan-timeout", help="Seconds to wait for a vanished world to come back.")


def version(shown: bool) -> None:
    if shown:
        typer.echo(f"tether {__version__}")
        raise typer.Exit()


@app.callback()
def main(_: bool = typer.Option(False, "--version", callback=version, is_eager=True, help="Print the version.")):
    """Connectivity-preserving robot swarms over Eclipse Zenoh."""


@contextmanager
def clean_errors():
    """TetherError -> its message and exit code 1; Incomplete -> 3; Interrupted -> 128 + N."""
    try:
        yield
    except Interrupted as exc:
        typer.secho(f"tether: {exc}", fg=typer.colors.YELLOW, err=True)
        raise typer.Exit(exc.code) from None
    except Incomplete as exc:
        typer.secho(f"incomplete: {exc}", fg=typer.colors.YELLOW, err=True)
        raise typer.Exit(Incomplete.code) from None
    except TetherError as exc:
        typer.secho(f"error: {exc}", fg=typer.colors.RED, err=True)
        raise typer.Exit(1) from None
    except KeyboardInterrupt:
        raise typer.Exit(130) from None


def logs(verbose: bool) -> None:
    """tether's log on stderr; zenoh's own too when RUST_LOG asks for it (e.g. the router's
    access-control refusals: RUST_LOG=zenoh::net::routing::interceptor::access_control=trace)."""
    logging.basicConfig(
        level=logging.DEBUG if verbose else logging.INFO,
        stream=sys.stderr,
        format="%(asctime)s %(name)s %(levelname)s %(message)s",
    )
    if os.environ.get("RUST_LOG"):
        import zenoh

        zenoh.init_log_from_env_or("error")


def zenoh_config(mode: str | None, listen: list[str], connect: list[str], file: Path | None):
    from tether import bus

    return bus.config(mode, listen, connect, file)


def scenario_of(name: str, ticks, seed, robots, bound, cost, noise, replay: Path | None = None):
    """The scenario with every override checked, as the world, `sim` and `check` take it; with
    `replay`, the targets the world of that log applied, at the same ticks."""
    from tether import options

    options.seed(seed, "--seed")
    targets = None
    if replay is not None:
        from tether.monitor.analysis.inspect import targets as applied

        targets = applied(replay)
    return options.scenario(
        name, ticks=ticks, seed=seed, robots=robots, bound=bound, cost=cost, noise=noise, targets=targets
    )


def as_flags(**given) -> tuple[str, ...]:
    return tuple(part for k, v in given.items() if v is not None for part in (f"--{k.replace('_', '-')}", str(v)))


def recording(mirror: bool, every: int, ranges: bool, lambda2_every: int):
    from tether import options
    from tether.monitor.live.handler import Recording

    return Recording(
        mirror, options.count(every, "--every", 1), ranges, options.count(lambda2_every, "--lambda2-every", 0)
    )


def progress_bar(tick: int, ticks: int, rate: float) -> None:
    width = 30
    done = int(width * tick / max(ticks, 1))
    sys.stderr.write(f"\r  [{'#' * done}{'.' * (width - done)}] tick {tick}/{ticks}  {rate:7.1f} ticks/s")
    sys.stderr.flush()


AUDIT = ("violations", "unaudited")
TRAVEL = ("leader_path", "centroid_path", "max_leader_lag")


def summary_text(result: dict, extra: tuple[str, ...] = ()) -> str:
    recorded = ("recorded_ticks_per_second",) if "recorded_ticks_per_second" in result else ()  # the monitor's
    first = ("first_tick",) if result.get("first_tick") else ()  # only when it recorded late
    travel = ("robots", *first, "ticks", "links_initial", "links_final", "link_breaks", "disconnected_ticks", *TRAVEL)
    rest = ("held_steps", "rejected_messages", *extra, "wall_seconds", "ticks_per_second", *recorded, "mcap")
    reached = [f"tick {r['tick']}: target {r['target']}" for r in result.get("reached") or ()]  # a target's arrivals
    rows = [(k, result[k]) for k in travel if k in result] + [("reached", r) for r in reached]
    rows += [(k, result[k]) for k in rest if k in result]
    return "\n".join(f"  {k:<25} {v}" for k, v in rows)


@app.command()
def run(
    scenario: str = SCENARIO,
    agents: int = typer.Option(2, "--agents", "-k", help="Agent processes."),
    ticks: int | None = TICKS,
    seed: int | None = SEED,
    noise_seed: int | None = NOISE_SEED,
    robots: int | None = ROBOTS_N,
    bound: str | None = BOUND,
    cost: str | None = COST,
    noise: str | None = NOISE,
    replay_targets: Path | None = REPLAY,
    out: Path = typer.Option(Path("runs/run.mcap"), "--out", help="MCAP log to write."),
    summary: Path | None = typer.Option(None, "--summary", help="Summary JSON (default: beside --out)."),
    endpoint: str | None = typer.Option(None, "--endpoint", help="Where the world listens, e.g. tcp/127.0.0.1:7447."),
    deadline: float = DEADLINE,
    run_name: str | None = typer.Option(None, "--run", help="Run name (default: scenario-pid)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress line."),
    mirror: bool = MIRROR,
    every: int = EVERY,
    ranges: bool = RANGES,
    lambda2_every: int = LAMBDA2_EVERY,
    live: str | None = LIVE,
):
    """Run world, agents and monitor as separate processes on loopback, end to end."""
    from tether import launch, options

    with clean_errors():
        loaded = scenario_of(scenario, ticks, seed, robots, bound, cost, noise, replay_targets)
        options.seed(noise_seed, "--noise-seed")
        options.count(agents, "--agents", 1, loaded.robots)
        options.seconds(deadline, "--deadline")
        if run_name is not None:
            options.name(run_name)
        summary = summary or out.with_suffix(".json")
        options.outputs(out=out, summary=summary)
        record = recording(mirror, every, ranges, lambda2_every)
        if live is not None:
            options.live(live)
        plan = launch.Plan(
            scenario,
            agents,
            out,
            summary,
            endpoint,
            deadline,
            run=run_name,
            scenario_args=as_flags(
                ticks=ticks,
                seed=seed,
                noise_seed=noise_seed,
                robots=robots,
                bound=bound,
                cost=cost,
                noise=noise,
                replay_targets=replay_targets,
            ),
            monitor_args=(
                "--mirror" if record.mirror else "--no-mirror",
                "--every",
                str(record.every),
                "--ranges" if record.ranges else "--no-ranges",
                "--lambda2-every",
                str(record.lambda2_every),
                *(("--live", live) if live is not None else ()),
            ),
        )
        typer.echo(
            f"tether run: {loaded.name}, {loaded.robots} robots, {loaded.ticks} ticks, {agents} agent "
            f"processes -> {out}",
            err=True,
        )
        try:
            result = launch.run(plan, loaded.robots, None if quiet else progress_bar)
        except Incomplete as exc:
            if not quiet:
                sys.stderr.write("\n")
            if exc.result:
                typer.echo(summary_text(exc.result, AUDIT))
            raise
        if not quiet:
            sys.stderr.write("\n")
        typer.echo(summary_text(result, AUDIT))


@app.command()
def check(
    scenario: str = SCENARIO,
    ticks: int | None = TICKS,
    seed: int | None = SEED,
    robots: int | None = ROBOTS_N,
    bound: str | None = BOUND,
    cost: str | None = COST,
    noise: str | None = NOISE,
):
    """Validate a scenario and its overrides without running it."""
    with clean_errors():
        s = scenario_of(scenario, ticks, seed, robots, bound, cost, noise)
        leader = "no leader" if s.leader is None else f"leader {s.leader}, {len(s.turns)} turns"
        typer.echo(
            f"ok: {s.name}: {s.dim}D, {s.robots} robots, {s.initial_links} links at tick 0 (connected), "
            f"{s.ticks} ticks, seed {s.seed}, bound {s.params.bound}, cost {s.params.cost}, noise {s.noise}, "
            f"{leader}"
        )


@app.command()
def world(
    scenario: str | None = typer.Argument(None, help="A built-in scenario name or a TOML file (default: paper)."),
    run_name: str | None = typer.Option(
        None, "--run", help="Run name: the second chunk of every key (default: tether, or the --resume log's)."
    ),
    ticks: int | None = TICKS,
    seed: int | None = SEED,
    noise_seed: int | None = NOISE_SEED,
    robots: int | None = ROBOTS_N,
    bound: str | None = BOUND,
    cost: str | None = COST,
    noise: str | None = NOISE,
    replay_targets: Path | None = REPLAY,
    resume: Path | None = RESUME,
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    mode: str | None = MODE,
    zenoh_config_file: Path | None = ZCONF,
    deadline: float = DEADLINE,
    start_timeout: float = typer.Option(30.0, "--start-timeout", help="Seconds to wait for every robot's controller."),
    monitors: int = typer.Option(0, "--monitors", help="Monitors to wait for before tick 0."),
    rate: float | None = typer.Option(
        None, "--rate", help="Ticks per second at most, e.g. 10 for a run in real time (default: as fast as it goes)."
    ),
    progress: bool = typer.Option(False, "--progress", help="Print machine-readable progress lines."),
    summary: Path | None = typer.Option(
        None,
        "--summary",
        help="Write the final status (phase, ticks, seconds, held steps, rejections, per-stage profile) as JSON.",
    ),
    verbose: bool = VERBOSE,
):
    """The world alone: true positions, sensing, tick semantics. With --resume, a run taken up
    again from the last complete tick of its monitor's log."""
    from tether import bus, options
    from tether.world import node

    logs(verbose)
    bus.stop_on_signals()
    with clean_errors():
        options.seed(noise_seed, "--noise-seed")
        start = None
        if resume is None:
            loaded = scenario_of(scenario or "paper", ticks, seed, robots, bound, cost, noise, replay_targets)
        else:
            overrides = dict(ticks=ticks, seed=seed, robots=robots, bound=bound, cost=cost, noise=noise)
            loaded, start = resumed(resume, scenario, overrides, replay_targets, noise_seed)
            run_name, noise_seed = run_name or start.run, start.seed
        run_name = run_name or "tether"
        options.name(run_name)
        timing = node.Timing(
            options.seconds(deadline, "--deadline"),
            options.seconds(start_timeout, "--start-timeout"),
            options.count(monitors, "--monitors", 0),
            rate=None if rate is None else options.rate(rate, "--rate"),
        )
        options.outputs(summary=summary)
        conf = zenoh_config(mode, listen, connect, zenoh_config_file)

        def show(tick: int, total: int, rate: float) -> None:
            print(f"progress {tick} {total} {rate:.2f}", flush=True)

        first = 0 if start is None else start.tick
        extra = {} if start is None else {"resumed": {"tick": first, "log": str(resume), "read_seconds": start.seconds}}

        def write(status) -> None:
            if summary is not None:
                summary.parent.mkdir(parents=True, exist_ok=True)
                rate = round((status.tick - first) / status.seconds, 2) if status.seconds else None
                summary.write_text(
                    json.dumps({"run": run_name, **asdict(status), "ticks_per_second": rate, **extra}, indent=2) + "\n"
                )

        try:
            final = node.main(
                conf,
                loaded,
                run_name,
                None if start is None else start.ticks,
                noise_seed,
                timing,
                show if progress else None,
                None if start is None else node.Resume(start.state(), start.held, start.held_steps, str(resume)),
            )
        except Incomplete as exc:
            write(exc.result["status"])
            raise
        write(final)
        logging.getLogger("tether.world").info("run %s done at tick %d", run_name, final.tick)


def resumed(path: Path, scenario: str | None, overrides: dict, replay: Path | None, noise_seed: int | None):
    """(scenario, checkpoint) of the run to resume from the log at `path`, checked against the
    scenario and options given (OptionError if they disagree)."""
    from tether.monitor.analysis import resume
    from tether.monitor.analysis.checkpoint import checkpoint

    start = checkpoint(path)
    given = None
    if scenario is not None:
        given = scenario_of(scenario, **overrides, replay=replay)
    elif replay is not None or any(v is not None for v in overrides.values()):
        from tether.monitor.analysis.inspect import targets

        given = resume.overridden(start, **overrides, targets=None if replay is None else targets(replay))
    return resume.agreed(start, given, overrides["ticks"] is not None, noise_seed), start


@app.command()
def agent(
    run_name: str = RUN,
    robots: str | None = typer.Option(
        None, "--robots", help="Robots to steer whenever no one else does, e.g. 0-15,20 (default: all)."
    ),
    adopt: bool = typer.Option(
        False,
        "--adopt",
        help="Take a share of the robots no one steers (within --robots if given), at join and whenever"
        " an agent leaves; the adopters deal them out among themselves.",
    ),
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    mode: str | None = MODE,
    zenoh_config_file: Path | None = ZCONF,
    agent_id: str | None = typer.Option(None, "--id", help="Agent id (default: from the zenoh session id)."),
    info_timeout: float = INFO_TIMEOUT,
    orphan_timeout: float = ORPHAN_TIMEOUT,
    verbose: bool = VERBOSE,
):
    """An agent alone: joins the run at any tick, claims robots and steers them, each on its own readings."""
    from tether import bus, options
    from tether.agents import node

    logs(verbose)
    bus.stop_on_signals()
    with clean_errors():
        options.name(run_name)
        if agent_id is not None:
            options.name(agent_id, "--id")
        wanted = options.indices(robots) if robots else None
        conf = zenoh_config(mode, listen, connect, zenoh_config_file)
        stats = node.main(
            conf,
            run_name,
            wanted,
            agent_id,
            options.seconds(info_timeout, "--info-timeout"),
            options.seconds(orphan_timeout, "--orphan-timeout"),
            adopt=adopt,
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
    out: Path = typer.Option(
        Path("runs/run.mcap"),
        "--out",
        help="MCAP log to write; if it holds this run up to a monitor that stopped early, the next segment "
        "(x.1.mcap, ...) instead.",
    ),
    summary: Path | None = typer.Option(None, "--summary", help="Summary JSON to write."),
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    mode: str | None = MODE,
    zenoh_config_file: Path | None = ZCONF,
    info_timeout: float = INFO_TIMEOUT,
    mirror: bool = MIRROR,
    every: int = EVERY,
    ranges: bool = RANGES,
    lambda2_every: int = LAMBDA2_EVERY,
    live: str | None = LIVE,
    orphan_timeout: float = ORPHAN_TIMEOUT,
    verbose: bool = VERBOSE,
):
    """The monitor alone: checks connectivity of every tick, audits every step, writes the MCAP log.
    A log at --out from a monitor of this run that stopped before the run ended is kept: this one
    records the next segment (x.1.mcap, x.2.mcap, ...). Exits 3 if what it recorded is not the
    whole run from where it could start (it started late, after a gap, or the run did not end)."""
    from tether import bus, options
    from tether.monitor.analysis import segments
    from tether.monitor.live import node

    logs(verbose)
    bus.stop_on_signals()
    with clean_errors():
        options.name(run_name)
        options.outputs(out=out, summary=summary)
        record = recording(mirror, every, ranges, lambda2_every)
        conf = zenoh_config(mode, listen, connect, zenoh_config_file)
        result = node.main(
            conf,
            run_name,
            out,
            summary,
            options.seconds(info_timeout, "--info-timeout"),
            recording=record,
            orphan_timeout=options.seconds(orphan_timeout, "--orphan-timeout"),
            live=None if live is None else options.live(live),
        )
        typer.echo(summary_text(result, (*AUDIT, "resumed", "segment")))
        unseen = segments.unseen(result["first_tick"], result.get("resumed", {}), result.get("segment", {}))
        if result["phase"] != "done" or unseen:
            raise Incomplete(
                f"the log {result['mcap']} holds {result['reason']}"
                if result["phase"] != "done"
                else f"the log {result['mcap']} starts at tick {result['first_tick']}: {unseen}"
            )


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
    bus.stop_on_signals()
    with clean_errors():
        default = [] if zenoh_config_file else ["tcp/0.0.0.0:7447"]  # a config file says where it listens
        node.main(zenoh_config("router", listen or default, connect, zenoh_config_file))


@app.command()
def sim(
    scenario: str = SCENARIO,
    ticks: int | None = TICKS,
    seed: int | None = SEED,
    noise_seed: int | None = NOISE_SEED,
    robots: int | None = ROBOTS_N,
    bound: str | None = BOUND,
    cost: str | None = COST,
    noise: str | None = NOISE,
    replay_targets: Path | None = REPLAY,
    summary: Path | None = typer.Option(None, "--summary", help="Write the summary and link curve as JSON."),
):
    """The same scenario in one process, without the bus (the library's reference run)."""
    from tether import options
    from tether.sim import simulate

    with clean_errors():
        loaded = scenario_of(scenario, ticks, seed, robots, bound, cost, noise, replay_targets)
        options.seed(noise_seed, "--noise-seed")
        options.outputs(summary=summary)
        result = simulate(loaded, seed=noise_seed)
        data = {**result.summary(), "links": result.links}
        if summary is not None:
            summary.parent.mkdir(parents=True, exist_ok=True)
            summary.write_text(json.dumps(data) + "\n")
        typer.echo(summary_text(result.summary()))


@app.command()
def inspect(
    files: list[Path] = typer.Argument(
        ..., help="An MCAP log written by `tether run` or `tether monitor`, or several logs of one run."
    ),
    plots: Path | None = typer.Option(None, "--plots", help="Write the paper's figures (PNG) into this folder."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
    compare: list[Path] = typer.Option(
        [], "--compare", help="Other logs to draw beside this one in fig6-compare.png (needs --plots)."
    ),
):
    """Summarise a recorded run and verify its file; optionally plot Figs. 4-6 of the paper. Exits
    1 for a corrupt file, 3 for a log cut short or of a run that did not finish. Several logs of
    one run (a restarted monitor's segments, a resumed world's log) are summarised as one run,
    with the ticks no log recorded; exit 3 unless they hold it whole."""
    from tether import options
    from tether.monitor.analysis import inspect as reader

    with clean_errors():
        if compare and plots is None:
            raise TetherError("--compare draws into the --plots folder: give --plots too")
        if len(files) > 1:
            if plots is not None:
                raise TetherError("--plots draws one log: give one file")
            from tether.monitor.analysis import whole

            run = whole.read(files)
            typer.echo(json.dumps(run, indent=2) if as_json else whole.text(run))
            if not run["whole"]:
                raise Incomplete(f"the logs hold the run with {run['missing_ticks']} ticks missing or unfinished")
            return
        file = files[0]
        options.outputs(plots=plots)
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
        if summary["cut_short"] or summary["phase"] != "done":
            raise Incomplete(f"{file} is {'cut short' if summary['cut_short'] else 'of a run that did not finish'}")


def label_of(summary: dict) -> str:
    links = f"{summary.get('links_first')} → {summary.get('links_last')} links"
    return f"{summary.get('bound') or summary.get('run')}: {links}, {summary.get('link_breaks')} breaks"


@app.command()
def scenarios():
    """List the built-in scenarios."""
    from tether.scenario import BUILTINS, builtin

    with clean_errors():
        for name in BUILTINS:
            s = builtin(name)
            typer.echo(f"  {name:<10} {s.dim}D, {s.robots} robots, {s.ticks} ticks, bound {s.params.bound}")
