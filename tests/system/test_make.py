"""The README's front door: `make run` runs the paper's scenario end to end over the bus, in mode
'rng': the group travels the whole course with its leader, connected; and the README's example
summary is what it gives, row for row wherever the row is the seed's (everything but the wall
time and the rates). One paper-length run, so in the slow tier (`make reliability`)."""

import json
import re
import subprocess

import pytest
from conftest import ROOT, SEEDED, messages


def rows(text: str) -> dict[str, str]:
    return dict(m.groups() for m in re.finditer(r"^  ([a-z_0-9]+) +(\S.*)$", text, re.M))


def readme_rows() -> dict[str, str]:
    readme = (ROOT / "README.md").read_text()
    block = readme.split("<!-- summary:begin (make docs) -->", 1)[1].split("<!-- summary:end -->", 1)[0]
    return rows(block)


def test_make_help_lists_every_target():
    out = subprocess.run(["make", "help"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    for target in ("run", "test", "check", "reliability", "bench", "sim", "help"):
        assert f"make {target}" in out


def test_the_readme_shows_every_seeded_summary_row():
    shown = readme_rows()
    assert set(SEEDED) <= set(shown), sorted(set(SEEDED) - set(shown))


@pytest.mark.process
@pytest.mark.slow
def test_make_run_runs_the_paper_scenario_end_to_end_as_the_readme_shows(tmp_path):
    proc = subprocess.run(
        ["make", "run", f"RUNS={tmp_path}", "ARGS=--quiet"], cwd=ROOT, capture_output=True, text=True, timeout=900
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((tmp_path / "paper-rng.json").read_text())
    assert summary["robots"] == 32 and summary["ticks"] == 4633 and summary["states_recorded"] == 4634
    assert summary["disconnected_ticks"] == 0 and summary["held_steps"] == 0 and summary["violations"] == 0
    assert summary["links_initial"] == 167 and summary["links_final"] >= 400
    assert summary["leader_path"] >= 0.9 * 0.05 * 4633 and summary["max_leader_lag"] <= 2 * 13.0
    links = [m.links for m in messages(tmp_path / "paper-rng.mcap", "/monitor/connectivity")]
    assert len(links) == 4634 and links[-1] == summary["links_final"]
    fresh, shown = rows(proc.stdout), readme_rows()
    assert {k: fresh.get(k) for k in SEEDED} == {k: shown[k] for k in SEEDED}
