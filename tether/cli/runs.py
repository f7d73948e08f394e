"""`run`, `sim`, `check` and `scenarios`: a scenario end to end, in processes or in one."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from tether.cli.common import (
    AUDIT,
    REPLAY,
    RUN_DEADLINE,
    SCENARIO,
    Overrides,
    Progress,
    Record,
    as_flags,
    clean_errors,
    grouped,
    summary_text,
)
from tether.errors import Incomplete


@grouped
def run(
    scenario: str = SCENARIO,
    agents: int = typer.Option(2, "--agents", "-k", help="Agent processes."),
    over: Overrides = Overrides(),
    replay_targets: Path | None = REPLAY,
    out: Path = typer.Option(Path("runs/run.mcap"), "--out", help="MCAP log to write."),
    summary: Path | None = typer.Option(None, "--summary", help="Summary JSON (default: beside --out)."),
    endpoint: str | None = typer.Option(None, "--endpoint", help="Where the world listens, e.g. tcp/127.0.0.1:7447."),
    deadline: str = RUN_DEADLINE,
    run_name: str | None = typer.Option(None, "--run", help="Run name (default: scenario-pid)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress line."),
    record: Record = Record(),
):
    """Run world, agents and monitor as separate processes on loopback, end to end."""
    from tether import launch, options

    with clean_errors():
        loaded = over.scenario(scenario, replay_targets)
        options.count(agents, "--agents", 1, loaded.robots)
        wait = options.deadline(deadline)
        if run_name is not None:
            options.name(run_name)
        if endpoint is not None:
            options.endpoint(endpoint)
        summary = summary or out.with_suffix(".json")
        options.outputs(out=out, summary=summary, logs=launch.logs_of(out))
        plan = launch.Plan(
            scenario,
            agents,
            out,
            summary,
            endpoint,
            wait,
            run=run_name,
            scenario_args=over.flags() + as_flags(replay_targets=replay_targets),
            monitor_args=record.flags(),
        )
        typer.echo(
            f"tether run: {loaded.name}, {loaded.robots} robots, {loaded.ticks} ticks, {agents} agent "
            f"processes -> {out}",
            err=True,
        )
        shown = Progress()
        try:
            result = launch.run(plan, loaded.robots, None if quiet else shown)
        except Incomplete as exc:
            shown.end()
            if exc.result:
                typer.echo(summary_text(exc.result, AUDIT))
            raise
        shown.end()
        typer.echo(summary_text(result, AUDIT))


@grouped
def sim(
    scenario: str = SCENARIO,
    over: Overrides = Overrides(),
    replay_targets: Path | None = REPLAY,
    summary: Path | None = typer.Option(None, "--summary", help="Write the summary and link curve as JSON."),
):
    """The same scenario in one process, without the bus (the library's reference run)."""
    from tether import options
    from tether.sim import simulate

    with clean_errors():
        loaded = over.scenario(scenario, replay_targets)
        options.outputs(summary=summary)
        result = simulate(loaded, seed=over.noise_seed)
        data = {**result.summary(), "links": result.links}
        if summary is not None:
            summary.parent.mkdir(parents=True, exist_ok=True)
            summary.write_text(json.dumps(data) + "\n")
        typer.echo(summary_text(result.summary()))


def law_text(chosen) -> str:
    """`bound rng`, or `law NAME VERSION {params}` for a law other than tether's own."""
    if chosen.builtin:
        return f"bound {chosen.name}"
    return f"law {chosen.name} {chosen.version}" + (f" {chosen.params}" if chosen.params else "")


@grouped
def check(scenario: str = SCENARIO, over: Overrides = Overrides()):
    """Validate a scenario and its overrides without running it."""
    with clean_errors():
        s = over.scenario(scenario)
        leader = "no leader" if s.leader is None else f"leader {s.leader}, {len(s.turns)} turns"
        typer.echo(
            f"ok: {s.name}: {s.dim}D, {s.robots} robots, {s.initial_links} links at tick 0 (connected), "
            f"{s.ticks} ticks, seed {s.seed}, {law_text(s.law)}, cost {s.params.cost}, noise {s.noise}, "
            f"{leader}"
            + (  # an open group (§VII): judged at their ticks, not here
                f", {sum(len(p) for _, p in s.joins)} joins and {sum(len(r) for _, r, _ in s.leaves)} leaves scheduled"
                if s.joins or s.leaves
                else ""
            )
        )


def scenarios():
    """List the built-in scenarios."""
    from tether.scenario import BUILTINS, builtin

    with clean_errors():
        for name in BUILTINS:
            s = builtin(name)
            typer.echo(f"  {name:<10} {s.dim}D, {s.robots} robots, {s.ticks} ticks, bound {s.params.bound}")
