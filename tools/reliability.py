"""docs/reliability.md from the fault and bad-input tests themselves.

Every such test appends JSON lines to the file named by TETHER_RELIABILITY, one per class of fault
or bad input it tried (tests/system/test_hostile.py has the format):

    {"test", "class", "tried", "rejected": {"<process>/<reason>" or "<reason>": n}, "lost"}

with, optionally, "case" (a variant of the class: a bound mode, a netem setting), "unit" (what
`tried` counts), "note" (what the test measured, in words) and "about" (what the class is).
`lost` is what was lost that should not have been (the goal: 0); null: the test could not tell.

    python tools/reliability.py                 # run the tests that report, then write the page
    python tools/reliability.py --from F.jsonl  # write the page from lines already written
    python tools/reliability.py -k cut -- -x    # only some of them; after --: more pytest options

The tests run are every file under tests/ that names TETHER_RELIABILITY (so tests added later
that report the same way are picked up), or the paths given; then (unless paths are given, or
--no-slow) every other file's tests marked `slow`, the tier `make test` leaves out for time, so
that CI (`make test`, then `make reliability`) runs every test once. Any class found in the lines gets
its rows, known or not. The page says when and at which commit it was made, and each test's
outcome. Exit status: pytest's if it failed, else 1 if anything was lost, else 0."""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = "TETHER_RELIABILITY"
REPRODUCED = (
    "What a rerun reproduces: the rows (every test, class and case) and **lost** (0 everywhere); "
    "not the counts. The fuzz rows (`test_wire_fuzz`) count what Hypothesis drew, a new random "
    "sample at every run, and the process rows' `held` and `wrong-tick` counts depend on the "
    "machine's timing under the fault."
)
ABOUT = {  # what a class is, for the classes known when this was written; others are listed as found
    "host-cut-adopt": "a host's link cut mid-run; its robots hold, an `--adopt` agent on another host takes them",
    "netem-loss-delay": "loss and delay on one agent host's link, both ways (`tc netem`, or its userspace stand-in)",
    "host-partition-heal": "a host's link cut for longer than zenoh's lease, then back: its agent should steer again",
    "world-crash-resume": "the world killed mid-run and started again with the same command line",
    "monitor-crash-restart": "the monitor killed mid-run and started again: a new log segment states the gap",
    "run": "the whole hostile run against a clean one: held steps, states off the library's, unaudited steps",
    "second-world": "a second world started on a run that one serves",
    "adopters-split": "`--adopt` agents started together split the robots, then one leaves (SIGTERM); "
    "lost: robots beyond a one-robot spread, or unowned",
    "given-before-adopter": "an agent given `--robots 0-15` and an adopter with a smaller id started together; "
    "lost: given robots the given agent did not get, or robots unowned",
}


def discover() -> list[str]:
    """The test files that report: every tests/**/*.py that names the variable."""
    found = []
    for path in sorted((ROOT / "tests").rglob("*.py")):
        if path.name.startswith("test_") and ENV in path.read_text(errors="replace"):
            found.append(str(path.relative_to(ROOT)))
    return found


def run_pytest(args: list[str], junit: Path, jsonl: Path, extra: list[str]) -> int:
    basetemp = tempfile.mkdtemp(prefix="tether-reliability-")
    command = [sys.executable, "-m", "pytest", *args, f"--basetemp={basetemp}", "-p", "no:cacheprovider"]
    command += [f"--junitxml={junit}", "-o", "junit_family=xunit1", *extra]
    print("$", " ".join(command), flush=True)
    code = subprocess.run(command, cwd=ROOT, env={**os.environ, ENV: str(jsonl)}).returncode
    return 0 if code == 5 else code  # 5: nothing selected (a -k that names none of them)


def run_tests(paths: list[str], jsonl: Path, junit: Path, extra: list[str], slow: bool) -> int:
    """The reporting tests (every test of `paths`), then, with `slow`, the slow tier of every
    other file (`-m slow`: what `make test` leaves out for time), each with its junit report."""
    jsonl.parent.mkdir(parents=True, exist_ok=True)
    jsonl.write_text("")
    subprocess.run([sys.executable, "-m", "tether.warm"], cwd=ROOT, check=True)  # compiled kernels, once
    code = run_pytest(paths, junit, jsonl, extra)
    if slow:
        others = [f"--ignore={p}" for p in paths]
        code = run_pytest(["tests", "-m", "slow", *others], slow_junit(junit), jsonl, extra) or code
    return code


def slow_junit(junit: Path) -> Path:
    return junit.with_name(junit.name.replace(".junit.xml", "") + ".slow.junit.xml")


def read_rows(jsonl: Path) -> list[dict]:
    rows = []
    for n, line in enumerate(jsonl.read_text().splitlines(), 1):
        if line.strip():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError as exc:
                raise SystemExit(f"{jsonl}:{n}: not a JSON line: {exc}") from None
    return rows


def outcomes(junit: Path | None) -> list[tuple[str, str, float, str]]:
    """(test, outcome, seconds, message) per test case of a junit XML report."""
    if junit is None or not junit.exists() or not junit.stat().st_size:
        return []
    out = []
    for case in ET.parse(junit).getroot().iter("testcase"):
        where = case.get("classname", "").replace(".", "/") + ".py"
        name = f"{where}::{case.get('name', '')}"
        outcome, message = "passed", ""
        for tag in ("failure", "error", "skipped"):
            found = case.find(tag)
            if found is not None:
                outcome = {"failure": "failed", "error": "error", "skipped": "skipped"}[tag]
                if tag == "skipped" and "xfail" in (found.get("type") or "") + (found.get("message") or ""):
                    outcome = "xfailed"
                message = (found.get("message") or "").splitlines()[0][:300] if found.get("message") else ""
                break
        out.append((name, outcome, float(case.get("time", 0) or 0), message))
    return out


def module(test: str) -> str:
    return test.split("::")[0]


def group(rows: list[dict]) -> list[dict]:
    """Rows of one (test module, class, case) summed: tried, rejected by key, lost (None if any is)."""
    merged: dict[tuple, dict] = {}
    for row in rows:
        key = (module(str(row.get("test", "?"))), str(row.get("class", "?")), str(row.get("case", "")))
        into = merged.setdefault(
            key, {"test": key[0], "class": key[1], "case": key[2], "tried": 0, "rejected": Counter(), "lost": 0}
        )
        into["tried"] += int(row.get("tried") or 0)
        into["rejected"].update({str(k): int(v) for k, v in (row.get("rejected") or {}).items()})
        lost = row.get("lost")
        into["lost"] = None if lost is None or into["lost"] is None else into["lost"] + int(lost)
        into.setdefault("runs", 0)
        into["runs"] += 1
        if row.get("unit"):
            into["unit"] = row["unit"]
        if row.get("about"):
            ABOUT.setdefault(key[1], str(row["about"]))
        if row.get("note"):
            into.setdefault("notes", []).append(str(row["note"]))
    return list(merged.values())


def by_whom(rejected: Counter) -> str:
    """`world: held 12, wrong-tick 3; monitor: schema 1`, largest first within each process."""
    if not rejected:
        return "—"
    per: dict[str, list[tuple[str, int]]] = defaultdict(list)
    for key, n in rejected.items():
        who, _, reason = key.rpartition("/") if "/" in key else ("", "", key)
        if "/" in who and not who.startswith("agent:"):  # a reason with a slash of its own
            who, reason = key.split("/", 1)
        per[who].append((reason, n))
    parts = []
    for who in sorted(per, key=lambda w: (w != "world", w != "monitor", w)):
        reasons = ", ".join(f"{r} {n}" for r, n in sorted(per[who], key=lambda x: (-x[1], x[0])))
        parts.append(f"{who}: {reasons}" if who else reasons)
    return "; ".join(parts)


def cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def write_page(rows: list[dict], tests: list[tuple[str, str, float, str]], out: Path, how: str) -> bool:
    """Write the page; True if nothing was lost (and something was tried)."""
    groups = sorted(group(rows), key=lambda g: (g["test"], g["class"], g["case"]))
    commit = git("rev-parse", "HEAD") or "unknown"
    dirty = git("status", "--porcelain", "--untracked-files=no")
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lost_total = sum(g["lost"] for g in groups if g["lost"] is not None)
    unknown = [g for g in groups if g["lost"] is None]
    clean = bool(groups) and not lost_total and not unknown
    lines = [
        "# Reliability: faults and bad input, and what they cost",
        "",
        "<!-- generated by tools/reliability.py from the tests' own reports: do not edit by hand -->",
        "",
        f"Generated {now} at commit `{commit[:12]}`"
        + (" (with uncommitted changes in the working tree)" if dirty else "")
        + f", by `{how}`.",
        "",
        "Each fault and bad-input test appends one JSON line per class of what it tried to the file "
        f"named by `{ENV}` (`make reliability` sets it and runs them); this page is those lines, summed "
        "per test, class and case. **Tried** is how many times (in the row's unit); **rejected, by "
        "whom** is what each process refused or held, by reason (`world: held` counts robots the world "
        "held still for want of a timely command: expected under a fault, and always safe); **lost** is "
        "what was lost that should not have been: the goal is 0 everywhere (`?`: the test could not "
        "tell).",
        "",
        REPRODUCED,
        "",
        (
            f"**Lost: nothing**, in {len(groups)} rows from {len({g['test'] for g in groups})} test files."
            if clean
            else f"**Lost: {lost_total}**"
            + (f", and {len(unknown)} rows the tests could not tell" if unknown else "")
            + f", in {len(groups)} rows. The rows with a loss are marked **bold**."
        ),
        "",
        "| test | class | case | tried | rejected, by whom | lost |",
        "| --- | --- | --- | ---: | --- | ---: |",
    ]
    for g in groups:
        lost = "?" if g["lost"] is None else str(g["lost"])
        mark = "**" if g["lost"] != 0 else ""
        tried = f"{g['tried']:,}" + (f" {g['unit']}" if g.get("unit") else "")
        lines.append(
            f"| {cell(Path(g['test']).stem if '/' in g['test'] else g['test'])} | {mark}{cell(g['class'])}{mark} "
            f"| {cell(g['case'] or '')} | {cell(tried)} | {cell(by_whom(g['rejected']))} | {mark}{lost}{mark} |"
        )
    about = sorted({g["class"] for g in groups if g["class"] in ABOUT})
    if about:
        lines += ["", "## The classes", ""]
        lines += [f"- `{cls}`: {ABOUT[cls]}." for cls in about]
        others = sorted({g["class"] for g in groups if g["class"] not in ABOUT})
        if others:
            lines.append(
                "- the others are named by the test that reports them (see its docstring): "
                + ", ".join(f"`{c}`" for c in others)
                + "."
            )
    noted = [g for g in groups if g.get("notes")]
    if noted:
        lines += ["", "## What the tests measured", ""]
        for g in noted:
            title = g["class"] + (f", {g['case']}" if g["case"] else "")
            for note in g["notes"]:
                lines.append(f"- **{cell(title)}** ({Path(g['test']).stem}): {note}")
    if tests:
        lines += ["", "## The tests that ran", ""]
        per: dict[str, Counter] = defaultdict(Counter)
        seconds: dict[str, float] = defaultdict(float)
        for name, outcome, took, _ in tests:
            per[name.split("::")[0]][outcome] += 1
            seconds[name.split("::")[0]] += took
        lines += ["| test file | outcomes | seconds |", "| --- | --- | ---: |"]
        for where in sorted(per):
            counted = ", ".join(f"{n} {o}" for o, n in sorted(per[where].items()))
            lines.append(f"| {cell(where)} | {cell(counted)} | {seconds[where]:.0f} |")
        odd = [(n, o, m) for n, o, _, m in tests if o != "passed"]
        if odd:
            lines += ["", "Not passed:", ""]
            lines += [f"- `{cell(n)}`: **{o}**" + (f" ({cell(m)})" if m else "") for n, o, m in odd]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    return clean


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra: list[str] = []
    if "--" in argv:
        at = argv.index("--")
        argv, extra = argv[:at], argv[at + 1 :]
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="*", help="test files or node ids (default: every file that reports)")
    parser.add_argument("--from", dest="source", type=Path, help="write the page from this JSON-lines file only")
    parser.add_argument("--junit", type=Path, help="with --from: a junit XML report of the same run")
    parser.add_argument("--jsonl", type=Path, default=ROOT / "runs" / "reliability.jsonl", help="where the lines go")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "reliability.md")
    parser.add_argument("-k", dest="keyword", help="pytest -k expression")
    parser.add_argument("--no-slow", action="store_true", help="the reporting tests only, not the slow tier")
    args = parser.parse_args(argv)
    code = 0
    if args.source is not None:
        jsonl, junit = args.source, args.junit
        how = f"tools/reliability.py --from {args.source}"
    else:
        paths = args.paths or discover()
        if args.keyword:
            extra = ["-k", args.keyword, *extra]
        jsonl, junit = args.jsonl, args.jsonl.with_suffix(".junit.xml")
        slow_junit(junit).unlink(missing_ok=True)
        code = run_tests(paths, jsonl, junit, extra, slow=not args.paths and not args.no_slow)
        how = "make reliability" if os.environ.get("MAKELEVEL") else "tools/reliability.py " + " ".join(sys.argv[1:])
        how = how.strip()
    rows = read_rows(jsonl) if jsonl.exists() else []
    ran = outcomes(junit) + (outcomes(slow_junit(junit)) if junit is not None else [])
    clean = write_page(rows, ran, args.out, how)
    print(f"wrote {args.out}: {len(rows)} lines; " + ("nothing lost" if clean else "something lost (see the page)"))
    if code:
        return code
    return 0 if clean else 1


if __name__ == "__main__":
    sys.exit(main())
