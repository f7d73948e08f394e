"""`check-law`, `laws` and `sweep`: plug-in steering laws (docs/laws.md), checked against the
paper's assumptions, listed, and compared over seeds and parameter values."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from tether.cli.common import LAW_SET, SCENARIO, TICKS, clean_errors
from tether.errors import Nonconforming, OptionError


def check_law(
    name: str = typer.Argument(..., help="The law: one of tether's own, an installed entry point, or module:function."),
    law_set: list[str] = LAW_SET,
    scenario: str = typer.Option("paper", "--scenario", help="The scenario whose sensing parameters the law gets."),
    seed: int = typer.Option(0, "--seed", help="Seed of the random readings."),
    dims: str = typer.Option("2,3", "--dims", help="Dimensions to check: 2, 3 or 2,3."),
):
    """Check a law's conformance: one line per property, a counterexample for each that fails."""
    from tether import conformance, options

    with clean_errors():
        options.seed(seed, "--seed")
        wanted = sorted({int(d) for d in options.indices(dims, "--dims")})
        if not set(wanted) <= {2, 3}:
            raise OptionError("--dims", f"give 2, 3 or 2,3, not {dims!r}")
        loaded = options.scenario(scenario, law=name, law_params=options.settings(law_set, "--law-set") or None)
        chosen = loaded.law
        typer.echo(f"law {chosen.name} {chosen.version} {chosen.params or ''}".rstrip())
        found = conformance.law_properties(chosen, loaded.params, tuple(wanted), seed)
        for p in found:
            typer.echo(f"  {p.line()}")
        failed = [p for p in found if not p.ok]
        if failed:
            raise Nonconforming(f"law {chosen.name!r} fails {len(failed)} of {len(found)} properties")


def laws():
    """List the laws that can be chosen by name: tether's own, then the installed ones."""
    from tether import laws as registry

    with clean_errors():
        for name in registry.names():
            loaded, version = registry.load(name)
            own = "tether's own" if name in registry.OWN else (loaded.steer.__module__ or "")
            typer.echo(f"  {name:<12} {version:<10} {own}")


def _progress(done: int, total: int, row: dict | None) -> None:
    width = 30
    filled = int(width * done / max(total, 1))
    last = "" if row is None else f"  {row['law']} seed {row['seed']}: {row['link_breaks']} breaks"
    sys.stderr.write(f"\r  [{'#' * filled}{'.' * (width - filled)}] {done}/{total} runs{last:<48}")
    sys.stderr.flush()


def sweep(
    scenario: str = SCENARIO,
    laws_: str = typer.Option("rng", "--laws", help="Laws, comma-separated, e.g. rng,corner,mypkg:flock."),
    seeds: str = typer.Option("0", "--seeds", help="Seeds, e.g. 0-9 or 0,3,5."),
    values: list[str] = typer.Option(
        [],
        "--set",
        help="A scenario setting and its values, KEY=V1,V2 (repeatable; law.KEY for the law's own "
        "parameters), e.g. leader_speed=0.05,0.1.",
    ),
    ticks: int | None = TICKS,
    out: Path = typer.Option(Path("runs/sweep"), "--out", help="Base name: writes OUT.csv, OUT.json and OUT.png."),
    jobs: int = typer.Option(0, "--jobs", "-j", help="Processes (0: one per core)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress line."),
):
    """Simulate every law x setting x seed in process on all cores; a table (CSV, JSON) and a
    figure of links, breaks and leader travel per law. Resumes: rows already in OUT.csv are kept."""
    import os

    from tether import options
    from tether import sweep as sweeping

    with clean_errors():
        names = [n.strip() for n in laws_.split(",") if n.strip()]
        if not names:
            raise OptionError("--laws", "give at least one law")
        chosen_seeds = options.indices(seeds, "--seeds")
        grid: dict[str, list] = {}
        for item in values:
            key, eq, text = item.partition("=")
            if not eq or not key.strip() or not text.strip():
                raise OptionError("--set", f"give KEY=V1,V2, not {item!r}")
            grid[key.strip()] = [options.settings([f"v={v}"], "--set")["v"] for v in text.split(",")]
        if ticks is not None:
            options.count(ticks, "--ticks", 1)
        for seed in chosen_seeds:
            options.seed(seed, "--seeds")
        options.count(jobs, "--jobs", 0)
        options.outputs(summary=out.with_suffix(".csv"))
        todo = sweeping.jobs(scenario, names, chosen_seeds, grid, ticks)
        for job in {(j.law, j.settings): j for j in todo}.values():
            sweeping.check(job)  # every law and setting, before anything runs
        workers = jobs or os.cpu_count() or 1
        typer.echo(f"tether sweep: {scenario}, {len(todo)} runs on {workers} processes -> {out}.csv", err=True)
        rows = sweeping.run(todo, out, workers, None if quiet else _progress)
        if not quiet:
            sys.stderr.write("\n")
        sweeping.plot(rows, out.with_suffix(".png"))
        summary = sweeping.table(rows)
        typer.echo(f"  {'law':<24} {'settings':<26} runs  links  breaks  disconnected  travel")
        for r in summary:
            typer.echo(
                f"  {r['law']:<24} {r['settings']:<26} {r['runs']:>4} {r['links_final']:>6} {r['link_breaks']:>7}"
                f" {r['disconnected_runs']:>13} {r['leader_travel']:>7}"
            )
        typer.echo(f"  -> {out.with_suffix('.csv')}, {out.with_suffix('.json')}, {out.with_suffix('.png')}")
