"""`inspect`: verify and summarise recorded runs, draw the paper's figures."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from tether.cli.common import clean_errors
from tether.errors import Incomplete, TetherError, shown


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
    1 for a corrupt file, 3 for a log that does not hold its run whole: cut short, of a run that
    did not finish, from a monitor that started late, or one segment of a restarted monitor's. Several logs of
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
        if summary["not_whole"]:
            raise Incomplete(f"{shown(str(file))} does not hold its run whole: {'; '.join(summary['not_whole'])}")


def label_of(summary: dict) -> str:
    links = f"{summary.get('links_first')} → {summary.get('links_last')} links"
    return f"{summary.get('bound') or summary.get('run')}: {links}, {summary.get('link_breaks')} breaks"
