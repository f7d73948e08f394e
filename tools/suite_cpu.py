"""A pytest plugin that weighs the suite in CPU seconds: for each test its wall time, the CPU of
the pytest process and the CPU of the processes it started and reaped (`RUSAGE_CHILDREN`, so a
`tether run`'s world, agents and monitor count), written as JSON and summed by file at the end.
Load on a shared machine stretches wall time; CPU seconds are what two cores must get through.

    PYTHONPATH=tools .venv/bin/python -m pytest -p suite_cpu -m "not slow and not reliability"
    (SUITE_CPU=path.json, default suite-cpu.json; serial: run it without -n)"""

from __future__ import annotations

import json
import os
import resource
import time
from collections import defaultdict

import pytest

_rows: list[dict] = []


def _now() -> tuple[float, float, float]:
    me, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.perf_counter(), me.ru_utime + me.ru_stime, children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    before = _now()
    yield
    after = _now()
    wall, me, children = (a - b for a, b in zip(after, before))
    _rows.append({"test": item.nodeid, "wall": wall, "self": me, "children": children})


def pytest_terminal_summary(terminalreporter):
    files: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0, 0.0])
    for row in _rows:
        total = files[row["test"].split("::")[0]]
        total[0], total[1], total[2] = total[0] + row["wall"], total[1] + row["self"], total[2] + row["children"]
    cpu = sum(r["self"] + r["children"] for r in _rows)
    write = terminalreporter.write_line
    started = sum(r["children"] for r in _rows)
    write(f"suite_cpu: {len(_rows)} tests, {cpu:.0f} CPU-s ({started:.0f} in the processes they started)")
    for name, (wall, me, children) in sorted(files.items(), key=lambda kv: -(kv[1][1] + kv[1][2]))[:15]:
        write(f"  {me + children:7.1f} CPU-s {wall:7.1f} s  {name}")
    with open(os.environ.get("SUITE_CPU", "suite-cpu.json"), "w") as f:
        json.dump(_rows, f, indent=0)
