"""Sweeps over laws, seeds and parameter values (`tether sweep`): every combination simulated in
process (`tether.sim.simulate`), on all cores (multiprocessing, spawn), one row each in a CSV
table appended as runs finish, so a sweep cut short resumes where it stopped (rows already in
its table are skipped); at the end the table as JSON and a figure of links, breaks and leader
travel per law."""

from __future__ import annotations

import csv
import itertools
import json
import multiprocessing
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from tether.errors import OptionError, RunError, TetherError

COLUMNS = (
    "scenario",
    "law",
    "settings",
    "seed",
    "ticks",
    "robots",
    "links_initial",
    "links_final",
    "link_breaks",
    "disconnected_ticks",
    "leader_path",
    "leader_course",
    "leader_travel",
    "centroid_path",
    "max_leader_lag",
    "law_faults",
    "wall_seconds",
)
KEY = ("scenario", "law", "settings", "seed", "ticks")
"""What makes a row: a sweep skips the combinations whose key its table already holds."""


@dataclass(frozen=True)
class Job:
    """One run of a sweep: a scenario (name or file), a law, settings (scenario overrides; `law.X`
    sets the law's parameter X), a seed and a tick count (None: the scenario's)."""

    scenario: str
    law: str
    settings: tuple[tuple[str, object], ...]
    seed: int
    ticks: int | None

    def overrides(self) -> dict:
        plain = {k: v for k, v in self.settings if not k.startswith("law.")}
        own = {k[4:]: v for k, v in self.settings if k.startswith("law.")}
        return {**plain, "law": self.law, "seed": self.seed, "law_params": own or None, "ticks": self.ticks}

    def key(self, ticks: int) -> tuple[str, ...]:
        return (self.scenario, self.law, settings_text(self.settings), str(self.seed), str(ticks))


def settings_text(settings) -> str:
    return json.dumps(dict(settings), sort_keys=True)


def grid(values: dict[str, list]) -> list[tuple[tuple[str, object], ...]]:
    """Every combination of the settings' values (--set k=a,b --set j=c: (k=a, j=c), (k=b, j=c))."""
    names = sorted(values)
    return [tuple(zip(names, combo)) for combo in itertools.product(*(values[n] for n in names))] or [()]


def jobs(scenario: str, laws: list[str], seeds: list[int], values: dict[str, list], ticks: int | None) -> list[Job]:
    return [Job(scenario, law, s, seed, ticks) for law in laws for s in grid(values) for seed in seeds]


def scenario_of(job: Job):
    from tether import options

    return options.scenario(job.scenario, **job.overrides())


def check(job: Job):
    """The job's scenario, validated (ScenarioError, LawError naming the field)."""
    return scenario_of(job)


def one(job: Job) -> dict:
    """Simulate one job; its row. A TetherError comes back as a RunError naming the job (one
    that a worker process can hand back)."""
    try:
        return _row(job)
    except TetherError as exc:
        raise RunError(f"sweep run {job.law} {settings_text(job.settings)} seed {job.seed}: {exc}") from None


def _row(job: Job) -> dict:
    from tether.sim import simulate

    scenario = scenario_of(job)
    result = simulate(scenario)
    s = result.summary()
    course = scenario.params.leader_speed * scenario.ticks if scenario.leader is not None else 0.0
    return {
        "scenario": job.scenario,
        "law": job.law,
        "settings": settings_text(job.settings),
        "seed": job.seed,
        "ticks": scenario.ticks,
        "robots": scenario.robots,
        "links_initial": s["links_initial"],
        "links_final": s["links_final"],
        "link_breaks": s["link_breaks"],
        "disconnected_ticks": s["disconnected_ticks"],
        "leader_path": s.get("leader_path", 0.0),
        "leader_course": round(course, 6),
        "leader_travel": round(s.get("leader_path", 0.0) / course, 6) if course else 0.0,
        "centroid_path": s.get("centroid_path", 0.0),
        "max_leader_lag": s.get("max_leader_lag", 0.0),
        "law_faults": sum(s.get("law_faults", {}).values()),
        "wall_seconds": s["wall_seconds"],
    }


def done_rows(table: Path) -> list[dict]:
    """The rows a table already holds (none if it does not exist)."""
    if not table.exists():
        return []
    with table.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if rows and set(rows[0]) != set(COLUMNS):
        raise OptionError("--out", f"{table} is not a sweep table of these columns: give another --out")
    return rows


def run(
    all_jobs: list[Job],
    out: Path,
    processes: int | None = None,
    on_progress: Callable[[int, int, dict | None], None] | None = None,
) -> list[dict]:
    """Run the jobs not yet in `out`.csv on `processes` cores (default: all), appending each row as
    it comes; then write `out`.json (every row) and return every row."""
    table = out.with_suffix(".csv")
    rows = done_rows(table)
    have = {tuple(str(r[k]) for k in KEY) for r in rows}
    ticks = {job: scenario_of(job).ticks for job in all_jobs}
    todo = [job for job in all_jobs if job.key(ticks[job]) not in have]
    table.parent.mkdir(parents=True, exist_ok=True)
    total, count = len(all_jobs), len(all_jobs) - len(todo)
    if on_progress is not None:
        on_progress(count, total, None)
    if todo:
        fresh = not table.exists() or table.stat().st_size == 0
        with table.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS)
            if fresh:
                writer.writeheader()
            workers = min(processes or os.cpu_count() or 1, len(todo))
            results = _results(todo, workers)
            for row in results:
                writer.writerow(row)
                f.flush()
                rows.append({k: str(v) for k, v in row.items()})
                count += 1
                if on_progress is not None:
                    on_progress(count, total, row)
    wanted = {job.key(ticks[job]) for job in all_jobs}
    mine = [typed(r) for r in rows if tuple(str(r[k]) for k in KEY) in wanted]
    out.with_suffix(".json").write_text(json.dumps(mine, indent=1) + "\n")
    return mine


def _results(todo: list[Job], workers: int):
    if workers <= 1:
        yield from map(one, todo)
        return
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        yield from pool.imap_unordered(one, todo)


INTS = ("seed", "ticks", "robots", "links_initial", "links_final", "link_breaks", "disconnected_ticks", "law_faults")


def typed(row: dict) -> dict:
    """A row read back from CSV with its numbers as numbers."""
    out: dict = {}
    for k in COLUMNS:
        v = row[k]
        out[k] = int(v) if k in INTS else v if k in ("scenario", "law", "settings") else float(v)
    return out


def table(rows: list[dict]) -> list[dict]:
    """Per law and settings: runs, mean final links, mean breaks, runs disconnected, mean leader travel."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["law"], r["settings"]), []).append(r)
    out = []
    for (law, settings), rs in groups.items():
        n = len(rs)
        out.append(
            {
                "law": law,
                "settings": settings,
                "runs": n,
                "links_final": round(sum(r["links_final"] for r in rs) / n, 1),
                "link_breaks": round(sum(r["link_breaks"] for r in rs) / n, 1),
                "disconnected_runs": sum(1 for r in rs if r["disconnected_ticks"] > 0),
                "leader_travel": round(sum(r["leader_travel"] for r in rs) / n, 3),
            }
        )
    return out


def plot(rows: list[dict], path: Path) -> None:
    """Links at the end, links broken and the leader's travel (its share of its course), one
    column of dots per law and settings, their mean as a bar."""
    try:
        import matplotlib
    except ImportError:
        raise OptionError("--plot", "the figure needs matplotlib: pip install 'tether[plots]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups: dict[str, list[dict]] = {}
    for r in rows:
        settings = json.loads(r["settings"])
        label = r["law"] + "".join(f"\n{k}={v}" for k, v in sorted(settings.items()))
        groups.setdefault(label, []).append(r)
    labels = list(groups)
    panels = (("links_final", "links at the end"), ("link_breaks", "links broken"), ("leader_travel", "leader travel"))
    fig, axes = plt.subplots(3, 1, figsize=(max(6.0, 1.5 * len(labels)), 9.0))
    for ax, (column, title) in zip(axes, panels):
        for i, label in enumerate(labels):
            values = [r[column] for r in groups[label]]
            ax.bar(i, sum(values) / len(values), color="0.85")
            ax.plot([i] * len(values), values, "o", ms=3, color="C0")
        ax.set_xticks(range(len(labels)), labels, fontsize=7)
        ax.set_title(title)
    axes[2].set_ylim(0, 1.05)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
