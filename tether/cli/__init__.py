"""The `tether` command: a thin typer layer, one module per command group. Each command parses,
validates everything it was given (tether.options) before anything starts, calls one function,
and turns errors into a clear one-line message and an exit code (README, "Errors and exit codes"):
0 done; 1 an error; 2 a usage error; 3 incomplete (aborted, recorded late, cut short);
128 + N interrupted by signal N."""

from __future__ import annotations

import typer

import tether.blas  # noqa: F401 (first: it sets OpenBLAS's threads before numpy loads)
from tether import __version__
from tether.cli import inspect, laws, nodes, robots, runs

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,
    help="Connectivity-preserving robot swarms over Eclipse Zenoh.",
)


def version(shown: bool) -> None:
    if shown:
        typer.echo(f"tether {__version__}")
        raise typer.Exit()


@app.callback()
def main(_: bool = typer.Option(False, "--version", callback=version, is_eager=True, help="Print the version.")):
    """Connectivity-preserving robot swarms over Eclipse Zenoh."""


for command in (runs.run, runs.check, nodes.world, nodes.agent, nodes.monitor, nodes.router, runs.sim):
    app.command()(command)
app.command()(inspect.inspect)
app.command()(runs.scenarios)
app.command("check-law")(laws.check_law)
app.command()(laws.laws)
app.command()(laws.sweep)
app.add_typer(robots.app, name="robots")
