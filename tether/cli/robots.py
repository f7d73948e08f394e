"""`tether robots join|leave`: ask a running world to take a robot into its group or let one go
(the paper's §VII), and print the world's decision. The world judges the request at the start of
its next tick (tether.model.group); a refusal is an error (exit 1) naming its reason."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import typer

from tether.cli.common import RUN, VERBOSE, Zenoh, clean_errors, cli, grouped, logs
from tether.errors import OptionError, RunError

if TYPE_CHECKING:
    from tether.wire import GroupRequest

app = typer.Typer(
    add_completion=False, no_args_is_help=True, rich_markup_mode=None, help="Robots joining or leaving a running group."
)
TIMEOUT = typer.Option(30.0, "--timeout", help="Seconds to wait for the world's decision.")
SOURCE = typer.Option(None, "--id", help="Who asks, as the world logs it (default: robots-<zenoh session id>).")


@dataclass(frozen=True)
class Asking:
    """Which run is asked, how long its world's decision is waited for, and who asks (--run, --timeout, --id)."""

    run_name: str = cli(RUN)
    timeout: float = cli(TIMEOUT)
    source: str | None = cli(SOURCE)

    def check(self) -> None:
        from tether import options

        options.name(self.run_name)
        if self.source is not None:
            options.name(self.source, "--id")

    def decided(self, zenoh: Zenoh, request: GroupRequest) -> str:
        """`request` put to the world of the run over `zenoh`: its decision in one line
        (RunError for a refusal, or for no decision within the timeout)."""
        from tether import options

        conf = zenoh.config()
        return _shown(ask(conf, self.run_name, request, options.seconds(self.timeout, "--timeout"), self.source))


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
@grouped
def join(
    coordinates: list[float] = typer.Argument(..., help="The newcomer's position in the world frame: X Y [Z]."),
    asking: Asking = Asking(),
    zenoh: Zenoh = Zenoh(),
    verbose: bool = VERBOSE,
):
    """A new robot at X Y [Z]: it takes the next unused index if the world accepts it (within d_m
    of a present robot, inside the arena)."""
    import numpy as np

    from tether.wire import GroupRequest
    from tether.wire.messages import JOIN

    logs(verbose)
    with clean_errors():
        asking.check()
        if len(coordinates) not in (2, 3):
            raise OptionError("X Y [Z]", f"give 2 or 3 coordinates, got {len(coordinates)}")
        typer.echo(asking.decided(zenoh, GroupRequest(JOIN, np.array(coordinates, dtype=float))))


@app.command()
@grouped
def leave(
    index: int = typer.Argument(..., help="The robot's index."),
    split: bool = typer.Option(
        False, "--split", help="Leave even if the robot is a cut vertex: the group splits into the parts it joined."
    ),
    asking: Asking = Asking(),
    zenoh: Zenoh = Zenoh(),
    verbose: bool = VERBOSE,
):
    """Robot INDEX leaves the group, if the world lets it (not the leader, not a cut vertex unless
    --split)."""
    from tether.wire import GroupRequest
    from tether.wire.messages import LEAVE

    logs(verbose)
    with clean_errors():
        asking.check()
        typer.echo(asking.decided(zenoh, GroupRequest(LEAVE, robot=index, split=split)))
