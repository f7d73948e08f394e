"""What every command shares: its options, its error handling, its log and its summary text.

Options that several commands take together are a group, a frozen dataclass whose fields carry
their typer option (`cli`): a command declares one parameter of the group's type and `grouped`
shows typer the group's options in its place, so each option is written once and the command
gets a typed object."""

from __future__ import annotations

import dataclasses
import functools
import inspect
import logging
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeGuard, TypeVar, cast, get_type_hints

import typer
from typer.models import OptionInfo

from tether.errors import Incomplete, Interrupted, RunError, TetherError, brief

SCENARIO = typer.Argument("paper", help="A built-in scenario name or a TOML file.")
RUN = typer.Option("tether", "--run", help="Run name: the second chunk of every key (tether/<run>/...).")
LISTEN = typer.Option([], "--listen", help="Zenoh endpoint to listen on (repeatable), e.g. tcp/0.0.0.0:7447.")
CONNECT = typer.Option([], "--connect", help="Zenoh endpoint to connect to (repeatable).")
MODE = typer.Option(None, "--mode", help="Zenoh mode: peer, client or router (default: the config file's, or peer).")
ZCONF = typer.Option(None, "--zenoh-config", help="A zenoh json5 config file; --mode/--listen/--connect override it.")
ROUTER_ZCONF = typer.Option(None, "--zenoh-config", help="A zenoh json5 config file; --listen/--connect override it.")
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
LAW = typer.Option(
    None,
    "--law",
    help="The steering law: one of tether's own (strict, corner, corner-all, safe, rng: the same as --bound), "
    "a law installed under the entry-point group tether.laws, or module:function (docs/laws.md).",
)
LAW_SET = typer.Option([], "--law-set", help="One of the law's own parameters, KEY=VALUE (repeatable; TOML values).")
NOISE = typer.Option(None, "--noise", help="Override the realised sensing errors: uniform, extreme or none.")
DEADLINE = typer.Option(
    "1",
    "--deadline",
    help="Seconds a tick waits for its commands, or none: wait for every robot with a live controller "
    "(a late command holds its robot, and the run is no longer the seed's).",
)
RUN_DEADLINE = typer.Option(
    "none",
    "--deadline",
    help="Seconds a tick waits for its commands; none (the default): wait for every robot with a live "
    "controller, so the run is its seed's whatever the load (a late command would hold its robot).",
)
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

if TYPE_CHECKING:
    from _typeshed import DataclassInstance
    from zenoh import Config

    from tether.monitor.live.handler import Recording
    from tether.scenario import Scenario

Command = TypeVar("Command", bound=Callable[..., Any])


def cli(option: OptionInfo, typed: Any = None) -> Any:
    """A group's field: its typer option, and the type typer parses it as when the field's own is
    not one typer takes (a repeatable option is a list on the command line, a tuple in the group)."""
    default = tuple(option.default) if isinstance(option.default, list) else option.default
    return dataclasses.field(default=default, metadata={"option": option, "typed": typed})


def _group(kind: object) -> TypeGuard[type[DataclassInstance]]:
    """Whether `kind` is a group: a dataclass whose every field is a `cli` option."""
    return (
        dataclasses.is_dataclass(kind)
        and isinstance(kind, type)
        and all("option" in f.metadata for f in dataclasses.fields(kind))
    )


def grouped(command: Command) -> Command:
    """The command as typer reads it: each parameter whose type is a group stands for the group's
    options, in its place and order (so `--help` lists them where they always were); the command
    is called with the group built from them."""
    hints, signature = get_type_hints(command), inspect.signature(command)
    groups: dict[str, type[DataclassInstance]] = {}
    params: list[inspect.Parameter] = []
    for param in signature.parameters.values():
        kind = hints.get(param.name)
        if not _group(kind):
            params.append(param.replace(annotation=hints.get(param.name, param.annotation)))
            continue
        groups[param.name] = kind
        types = get_type_hints(kind)
        for f in dataclasses.fields(kind):
            typed = f.metadata["typed"] or types[f.name]
            params.append(
                inspect.Parameter(f.name, param.POSITIONAL_OR_KEYWORD, default=f.metadata["option"], annotation=typed)
            )

    @functools.wraps(command)
    def called(**given: Any) -> Any:
        for name, kind in groups.items():
            values = {f.name: given.pop(f.name) for f in dataclasses.fields(kind)}
            given[name] = kind(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})
        return command(**given)

    called.__signature__ = signature.replace(parameters=params)  # type: ignore[attr-defined]  # (what typer reads)
    called.__annotations__ = {p.name: p.annotation for p in params}
    return cast(Command, called)


@dataclass(frozen=True)
class Overrides:
    """What a command that loads a scenario may override in it (--ticks, --seed, ..., --law-set)."""

    ticks: int | None = cli(TICKS)
    seed: int | None = cli(SEED)
    noise_seed: int | None = cli(NOISE_SEED)
    robots: int | None = cli(ROBOTS_N)
    bound: str | None = cli(BOUND)
    law: str | None = cli(LAW)
    law_set: tuple[str, ...] = cli(LAW_SET, list[str])
    cost: str | None = cli(COST)
    noise: str | None = cli(NOISE)

    def fields(self) -> dict[str, Any]:
        """The scenario's own fields given (None: not given), as `tether.options.scenario` takes them."""
        return dict(
            ticks=self.ticks, seed=self.seed, robots=self.robots, bound=self.bound, cost=self.cost, noise=self.noise
        )

    def scenario(self, name: str, replay: Path | None = None) -> Scenario:
        """The scenario with every override checked, as the world, `sim` and `check` take it; with
        `replay`, the targets the world of that log applied, at the same ticks."""
        from tether import options

        scenario = scenario_of(name, self, replay)
        options.seed(self.noise_seed, "--noise-seed")
        return scenario

    def flags(self) -> tuple[str, ...]:
        """The overrides given, as `tether world` takes them."""
        given = as_flags(
            ticks=self.ticks,
            seed=self.seed,
            noise_seed=self.noise_seed,
            robots=self.robots,
            bound=self.bound,
            cost=self.cost,
            noise=self.noise,
            law=self.law,
        )
        return given + tuple(part for item in self.law_set for part in ("--law-set", item))


@dataclass(frozen=True)
class Record:
    """What the monitor records and serves (--mirror, --every, --ranges, --lambda2-every, --live)."""

    mirror: bool = cli(MIRROR)
    every: int = cli(EVERY)
    ranges: bool = cli(RANGES)
    lambda2_every: int = cli(LAMBDA2_EVERY)
    live: str | None = cli(LIVE)

    def recording(self) -> Recording:
        """The monitor's recording options, checked."""
        return recording(self.mirror, self.every, self.ranges, self.lambda2_every)

    def served(self) -> tuple[str, int] | None:
        """The live view's (host, port), checked (None: none served)."""
        from tether import options

        return None if self.live is None else options.live(self.live)

    def flags(self) -> tuple[str, ...]:
        """These options, checked, as `tether monitor` takes them."""
        record = self.recording()
        self.served()
        return (
            "--mirror" if record.mirror else "--no-mirror",
            "--every",
            str(record.every),
            "--ranges" if record.ranges else "--no-ranges",
            "--lambda2-every",
            str(record.lambda2_every),
            *(("--live", self.live) if self.live is not None else ()),
        )


@dataclass(frozen=True)
class Zenoh:
    """Where a process's zenoh session listens and connects (--listen, --connect, --mode, --zenoh-config)."""

    listen: tuple[str, ...] = cli(LISTEN, list[str])
    connect: tuple[str, ...] = cli(CONNECT, list[str])
    mode: str | None = cli(MODE)
    zenoh_config_file: Path | None = cli(ZCONF)

    def config(self) -> Config:
        return zenoh_config(self.mode, self.listen, self.connect, self.zenoh_config_file)


@contextmanager
def clean_errors():
    """TetherError -> its message and exit code 1 (bad input: one short line, tether.errors.brief;
    a process that failed: the end of its own log, as it is);
    Incomplete -> 3; Interrupted -> 128 + N."""
    try:
        yield
    except Interrupted as exc:
        typer.secho(f"tether: {exc}", fg=typer.colors.YELLOW, err=True)
        raise typer.Exit(exc.code) from None
    except Incomplete as exc:
        typer.secho(f"incomplete: {exc}", fg=typer.colors.YELLOW, err=True)
        raise typer.Exit(Incomplete.code) from None
    except TetherError as exc:
        message = str(exc) if isinstance(exc, RunError) else brief(str(exc))  # a failed child's quotes its log
        typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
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
        from tether import bus

        bus.zenoh_log()  # (never at a level that prints a credential)


def zenoh_config(mode: str | None, listen: Sequence[str], connect: Sequence[str], file: Path | None) -> Config:
    from tether import bus

    return bus.config(mode, listen, connect, file)


def scenario_of(name: str, over: Overrides, replay: Path | None = None) -> Scenario:
    """The scenario with its overrides checked (--noise-seed aside: `Overrides.scenario`); with
    `replay`, the targets the world of that log applied, at the same ticks."""
    from tether import options

    options.seed(over.seed, "--seed")
    law_params = options.settings(over.law_set, "--law-set") or None
    targets = None
    if replay is not None:
        from tether.monitor.analysis.inspect import targets as applied

        targets = applied(replay)
    return options.scenario(name, **over.fields(), targets=targets, law=over.law, law_params=law_params)


def as_flags(**given) -> tuple[str, ...]:
    return tuple(part for k, v in given.items() if v is not None for part in (f"--{k.replace('_', '-')}", str(v)))


def recording(mirror: bool, every: int, ranges: bool, lambda2_every: int) -> Recording:
    from tether import options
    from tether.monitor.live.handler import Recording

    return Recording(
        mirror, options.count(every, "--every", 1), ranges, options.count(lambda2_every, "--lambda2-every", 0)
    )


class Progress:
    """The run's progress on stderr: on a terminal one line updated in place (carriage returns);
    otherwise (a log file, a pipe, CI) a plain line every `every` seconds, and the last tick's."""

    def __init__(self, stream=None, every: float = 5.0, terminal: bool | None = None):
        self.stream = stream or sys.stderr
        self.terminal = self.stream.isatty() if terminal is None else terminal
        self.every, self.shown = every, -math.inf
        self.last: int | None = None

    def __call__(self, tick: int, ticks: int, rate: float) -> None:
        if self.terminal:
            width = 30
            done = int(width * tick / max(ticks, 1))
            self.stream.write(f"\r  [{'#' * done}{'.' * (width - done)}] tick {tick}/{ticks}  {rate:7.1f} ticks/s")
        elif time.monotonic() - self.shown >= self.every or tick >= ticks:
            self.shown = time.monotonic()
            self.stream.write(f"  tick {tick}/{ticks}  {rate:.1f} ticks/s\n")
        self.last = tick
        self.stream.flush()

    def end(self) -> None:
        """Close the line in place, if one was begun."""
        if self.terminal and self.last is not None:
            self.stream.write("\n")
            self.stream.flush()


AUDIT = ("violations", "unaudited", "over_eq3")
TRAVEL = ("leader_path", "centroid_path", "max_leader_lag")


def summary_text(result: dict, extra: tuple[str, ...] = ()) -> str:
    recorded = ("recorded_ticks_per_second",) if "recorded_ticks_per_second" in result else ()  # the monitor's
    first = ("first_tick",) if result.get("first_tick") else ()  # only when it recorded late
    travel = ("robots", *first, "ticks", "links_initial", "links_final", "link_breaks", "disconnected_ticks", *TRAVEL)
    rest = ("held_steps", "rejected_messages", "law_faults", *extra, "wall_seconds", "ticks_per_second")
    rest += (*recorded, "mcap")
    reached = [f"tick {r['tick']}: target {r['target']}" for r in result.get("reached") or ()]  # a target's arrivals
    law = result.get("law") or {}
    named = [("law", f"{law['name']} {law['version']} {law['params'] or ''}".rstrip())] if law else []
    rows = named + [(k, result[k]) for k in travel if k in result] + [("reached", r) for r in reached]
    if result.get("joins") or result.get("leaves") or result.get("refusals"):  # an open group (§VII)
        rows += [(k, result[k]) for k in ("robots_start", "robots_end", "joins", "leaves")]
        rows.append(("refusals", ", ".join(f"{k} {v}" for k, v in result["refusals"].items()) or 0))
    rows += [(k, result[k]) for k in rest if k in result and (k != "law_faults" or result[k])]
    said = [f"  NOT REPRODUCIBLE: {result['not_reproducible']}"] if result.get("not_reproducible") else []
    return "\n".join([*(f"  {k:<25} {v}" for k, v in rows), *said])
