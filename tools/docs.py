"""`make docs`: the README's figures and numbers from fresh runs, so they cannot drift.

It runs what the README shows, as `make run` does (two agent processes, `--deadline none`):
`paper-rng` and `paper` (the paper's own law), writes the summary block of README.md (between its
`summary:begin` and `summary:end` markers) from the first, draws the figures README.md and
docs/results.md show (`tether inspect ... --plots docs/figures --compare ...` and
`docs/figures/corner/`), checks the numbers the README quotes from both runs, naming any that
differ (exit 1), and measures the bound modes in process for docs/safe-bound.md
(`tools/measure_bounds.py`: its tables, `docs/results/bounds.json` and `bounds-paper.png`; about
40 s of CPU).

    python tools/docs.py [--runs runs]

The tables of docs/results.md come from the tools its "Reproduce" section names (the travel sweep,
the Fig. 6 table, ...), and docs/reliability.md from `make reliability`."""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- summary:begin (make docs) -->", "<!-- summary:end -->"


def tether(*args: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "tether", *args]
    print("$ tether " + " ".join(args), file=sys.stderr, flush=True)
    return subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.PIPE, text=True)


def run(scenario: str, runs: Path) -> tuple[str, dict]:
    """(the summary `tether run` printed, with its first line; the summary JSON) of a fresh run."""
    out = runs / f"{scenario}.mcap"
    shown = tether("run", scenario, "--agents", "2", "--out", str(out), "--summary", str(out.with_suffix(".json")))
    head = f"tether run: {scenario}, "
    summary = json.loads(out.with_suffix(".json").read_text())
    first = f"{head}{summary['robots']} robots, {summary['ticks']} ticks, 2 agent processes -> runs/{out.name}"
    return first + "\n" + shown.stdout.rstrip("\n"), summary


def block(readme: str, text: str) -> str:
    """README.md with its summary block replaced by `text`."""
    before, rest = readme.split(BEGIN, 1)
    _, after = rest.split(END, 1)
    return f"{before}{BEGIN}\n```\n{text}\n```\n{END}{after}"


def quoted(readme: str, rng: dict, corner: dict) -> list[str]:
    """The README's sentences on both runs, checked against them: what differs, in words."""
    flat = " ".join(readme.split())
    wanted = [
        f"with {rng['links_final']} of {rng['robots'] * (rng['robots'] - 1) // 2} links at the end and "
        f"{rng['link_breaks']} breaks",
        f"({corner['links_final']} links) but breaks {corner['link_breaks']:,} links",
        f"its leader covers {corner['leader_path']:.0f} of its",
        f"the {rng['link_breaks']} links that broke",
    ]
    return [f"README.md does not say: {w!r}" for w in wanted if w not in flat]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=Path, default=ROOT / "runs")
    args = parser.parse_args(argv)
    runs = args.runs.resolve()
    runs.mkdir(parents=True, exist_ok=True)
    text, rng = run("paper-rng", runs)
    _, corner = run("paper", runs)
    readme_path = ROOT / "README.md"
    readme = block(readme_path.read_text(), re.sub(r"^(  mcap +).*$", r"\1runs/paper-rng.mcap", text, flags=re.M))
    readme_path.write_text(readme)
    figures = ROOT / "docs" / "figures"
    tether("inspect", str(runs / "paper-rng.mcap"), "--plots", str(figures), "--compare", str(runs / "paper.mcap"))
    tether("inspect", str(runs / "paper.mcap"), "--plots", str(figures / "corner"))
    print("$ python tools/measure_bounds.py", file=sys.stderr, flush=True)
    subprocess.run([sys.executable, str(ROOT / "tools" / "measure_bounds.py")], cwd=ROOT, check=True)
    problems = quoted(readme, rng, corner)
    for problem in problems:
        print(problem, file=sys.stderr)
    print(f"README.md's summary and {figures.relative_to(ROOT)}/ written from fresh runs", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
