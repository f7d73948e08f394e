"""`tether robots join|leave`: ask a running world to take a robot into its group or let one go
(the paper's §VII), and print the world's decision. The world judges the request at the start of
its next tick (tether.model.group); a refusal is an error (exit 1) naming its reason."""

from __future__ import annotations

import time
from pathlib import Path

import typer

from tether.cli.common import CONNECT, LISTEN, MODE, RUN, VERBOSE, ZCONF, clean_errors, logs, zenoh_config
from tether.errors import OptionError, RunError

app = typer.Typer(
    add_completion=False, no_args_is_help=True, rich_markup_mode=None, help="Robots joining or leaving a running group."
)
TIMEOUT = typer.Option(30.0, "--timeout", help="Seconds to wait for the world's decision.")
SOURCE = typer.Option(None, "--id", help="Who asks, as the world logs it (default: robots-<zenoh session id>).")


def ask(conf, run: str, request, timeout: float, source: str | None):
    """Put `request` (a wire GroupRequest without its source) to the world of `run` and return its
    decision (a GroupChange); RunError if no world answers or decides within `timeout` s."""
    from dataclasses import replace

    from tether import bus
    from tether.errors import WireError
    from tether.wire import GroupChange, keys

    with bus.open_session(conf) as session:
        source = source or f"robots-{str(session.zid())[:12]}"
        decisions = bus.subscriber(session, keys.regrouped(run), capacity=1024)
        bus.fetch_info(session, run, timeout)  # a world serves the run (RunError otherwise)
        session.put(keys.request(run, source), replace(request, source=source).encode())
        until = time.monotonic() + timeout
        while time.monotonic() < until:
            for sample in bus.drain(decisions):
                try:
                    change = GroupChange.decode(sample.payload.to_bytes())
                except WireError:
                    continue
                if change.source == source:
                    return change
            time.sleep(0.01)
    raise RunError(f"the world of run {run!r} decided nothing on the request within {timeout:g} s")


def _shown(change) -> str:
    """The decision in one line; RunError for a refusal."""
    if not change.applied:
        raise RunError(f"{change.kind} refused at tick {change.tick} ({change.reason}): {change.detail}")
    if change.kind == "join":
        where = [round(x, 6) for x in change.position.tolist()]
        return f"robot {change.robot} joined at {where} from tick {change.tick} ({change.members} robots in the group)"
    return f"robot {change.robot} left from tick {change.tick} ({change.members} robots in the group)"


@app.command()
def join(
    coordinates: list[float] = typer.Argument(..., help="The newcomer's position in the world frame: X Y [Z]."),
    run_name: str = RUN,
    timeout: float = TIMEOUT,
    source: str | None = SOURCE,
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    mode: str | None = MODE,
    zenoh_config_file: Path | None = ZCONF,
    verbose: bool = VERBOSE,
):
    """A new robot at X Y [Z]: it takes the next unused index if the world accepts it (within d_m
    of a present robot, inside the arena)."""
    import numpy as np

    from tether import options
    from tether.wire import GroupRequest
    from tether.wire.messages import JOIN

    logs(verbose)
    with clean_errors():
        options.name(run_name)
        if source is not None:
            options.name(source, "--id")
        if len(coordinates) not in (2, 3):
            raise OptionError("X Y [Z]", f"give 2 or 3 coordinates, got {len(coordinates)}")
        conf = zenoh_config(mode, listen, connect, zenoh_config_file)
        request = GroupRequest(JOIN, np.array(coordinates, dtype=float))
        typer.echo(_shown(ask(conf, run_name, request, options.seconds(timeout, "--timeout"), source)))


@app.command()
def leave(
    index: int = typer.Argument(..., help="The robot's index."),
    split: bool = typer.Option(
        False, "--split", help="Leave even if the robot is a cut vertex: the group splits into the parts it joined."
    ),
    run_name: str = RUN,
    timeout: float = TIMEOUT,
    source: str | None = SOURCE,
    listen: list[str] = LISTEN,
    connect: list[str] = CONNECT,
    mode: str | None = MODE,
    zenoh_config_file: Path | None = ZCONF,
    verbose: bool = VERBOSE,
):
    """Robot INDEX leaves the group, if the world lets it (not the leader, not a cut vertex unless
    --split)."""
    from tether import options
    from tether.wire import GroupRequest
    from tether.wire.messages import LEAVE

    logs(verbose)
    with clean_errors():
        options.name(run_name)
        if source is not None:
            options.name(source, "--id")
        conf = zenoh_config(mode, listen, connect, zenoh_config_file)
        request = GroupRequest(LEAVE, robot=index, split=split)
        typer.echo(_shown(ask(conf, run_name, request, options.seconds(timeout, "--timeout"), source)))
