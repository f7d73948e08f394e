"""`world`, `agent`, `monitor` and `router`: each part of a run alone, on any host."""

from __future__ import annotations

import json
import logging
from dataclasses import asdict
from pathlib import Path

import typer

from tether.cli.common import (
    AUDIT,
    CONNECT,
    DEADLINE,
    INFO_TIMEOUT,
    LISTEN,
    ORPHAN_TIMEOUT,
    REPLAY,
    RESUME,
    ROUTER_ZCONF,
    RUN,
    VERBOSE,
    Overrides,
    Record,
    Zenoh,
    clean_errors,
    grouped,
    logs,
    scenario_of,
    summary_text,
    zenoh_config,
)
from tether.errors import Incomplete, OptionError


@grouped
def world(
    scenario: str | None = typer.Argument(None, help="A built-in scenario name or a TOML file (default: paper)."),
    run_name: str | None = typer.Option(
        None, "--run", help="Run name: the second chunk of every key (default: tether, or the --resume log's)."
    ),
    over: Overrides = Overrides(),
    replay_targets: Path | None = REPLAY,
    resume: Path | None = RESUME,
    zenoh: Zenoh = Zenoh(),
    deadline: str = DEADLINE,
    start_timeout: float = typer.Option(30.0, "--start-timeout", help="Seconds to wait for every robot's controller."),
    monitors: int = typer.Option(
        0, "--monitors", help="Monitors to wait for before tick 0, and then to keep within --monitor-lag ticks of."
    ),
    monitor_lag: int = typer.Option(
        8, "--monitor-lag", help="With --monitors: tick k starts once every monitor has recorded tick k - LAG."
    ),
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
        options.seed(over.noise_seed, "--noise-seed")
        start, noise_seed = None, over.noise_seed
        if resume is None:
            loaded = scenario_of(scenario or "paper", over, replay_targets)
        else:
            if over.law is not None or over.law_set:
                raise OptionError("--law", "a resumed run keeps the law its log names: give no --law with --resume")
            loaded, start = resumed(resume, scenario, over, replay_targets)
            run_name, noise_seed = run_name or start.run, start.seed
        run_name = run_name or "tether"
        options.name(run_name)
        timing = node.Timing(
            options.deadline(deadline),
            options.seconds(start_timeout, "--start-timeout"),
            options.count(monitors, "--monitors", 0),
            rate=None if rate is None else options.rate(rate, "--rate"),
            lag=options.count(monitor_lag, "--monitor-lag", 1),
        )
        options.outputs(summary=summary)
        conf = zenoh.config()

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


def resumed(path: Path, scenario: str | None, over: Overrides, replay: Path | None):
    """(scenario, checkpoint) of the run to resume from the log at `path`, checked against the
    scenario and options given (OptionError if they disagree; the law is the log's)."""
    from tether.monitor.analysis import resume
    from tether.monitor.analysis.checkpoint import checkpoint

    start = checkpoint(path)
    given = None
    if scenario is not None:
        given = scenario_of(scenario, over, replay)
    elif replay is not None or any(v is not None for v in over.fields().values()):
        from tether.monitor.analysis.inspect import targets

        given = resume.overridden(start, **over.fields(), targets=None if replay is None else targets(replay))
    return resume.agreed(start, given, over.ticks is not None, over.noise_seed), start


@grouped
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
    newcomers: bool = typer.Option(
        False, "--newcomers", help="Steer the robots that join the run too (beside --robots), when no one else does."
    ),
    zenoh: Zenoh = Zenoh(),
    agent_id: str | None = typer.Option(None, "--id", help="Agent id (default: from the zenoh session id)."),
    law: str | None = typer.Option(
        None,
        "--law",
        help="The law this agent steers with (default: the run's, as its info names it); "
        "if it is not the run's, the agent refuses to join.",
    ),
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
        conf = zenoh.config()
        stats = node.main(
            conf,
            run_name,
            wanted,
            agent_id,
            options.seconds(info_timeout, "--info-timeout"),
            options.seconds(orphan_timeout, "--orphan-timeout"),
            adopt=adopt,
            law=law,
            newcomers=newcomers,
        )
        logging.getLogger("tether.agent").info(
            "agent %s done: %d readings, %d commands, rejected %s",
            stats.agent,
            stats.readings,
            stats.commands,
            stats.rejected,
        )


@grouped
def monitor(
    run_name: str = RUN,
    out: Path = typer.Option(
        Path("runs/run.mcap"),
        "--out",
        help="MCAP log to write; if it holds this run up to a monitor that stopped early, the next segment "
        "(x.1.mcap, ...) instead.",
    ),
    summary: Path | None = typer.Option(None, "--summary", help="Summary JSON to write."),
    zenoh: Zenoh = Zenoh(),
    info_timeout: float = INFO_TIMEOUT,
    record: Record = Record(),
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
        recording = record.recording()
        conf = zenoh.config()
        result = node.main(
            conf,
            run_name,
            out,
            summary,
            options.seconds(info_timeout, "--info-timeout"),
            recording=recording,
            orphan_timeout=options.seconds(orphan_timeout, "--orphan-timeout"),
            live=record.served(),
        )
        typer.echo(summary_text(result, (*AUDIT, "resumed", "segment")))
        unseen = segments.unseen(result["first_tick"], result.get("resumed", {}), result.get("segment", {}))
        if result["phase"] != "done" or unseen:
            raise Incomplete(
                f"the log {result['mcap']} holds {result['reason']}"
                if result["phase"] != "done"
                else f"the log {result['mcap']} starts at tick {result['first_tick']}: {unseen}"
            )


def router(
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    zenoh_config_file: Path | None = ROUTER_ZCONF,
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
