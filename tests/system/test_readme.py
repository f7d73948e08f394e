"""The README's example summary is what `make run` gives: the paper-rng scenario over the bus with
two agent processes and `--deadline none` (tether run's default), row for row wherever the row
is the seed's (everything but the wall time and the rates)."""

import re

import pytest
from conftest import ROOT, tether

pytestmark = pytest.mark.process
SEEDED = (
    "robots",
    "ticks",
    "links_initial",
    "links_final",
    "link_breaks",
    "disconnected_ticks",
    "leader_path",
    "centroid_path",
    "max_leader_lag",
    "held_steps",
    "rejected_messages",
    "violations",
    "unaudited",
)


def rows(text: str) -> dict[str, str]:
    return dict(m.groups() for m in re.finditer(r"^  ([a-z_0-9]+) +(\S.*)$", text, re.M))


def test_the_readme_s_summary_is_what_make_run_gives(tmp_path):
    readme = (ROOT / "README.md").read_text()
    block = readme.split("<!-- summary:begin (make docs) -->", 1)[1].split("<!-- summary:end -->", 1)[0]
    shown = rows(block)
    assert set(SEEDED) <= set(shown), sorted(set(SEEDED) - set(shown))
    out = tmp_path / "paper-rng.mcap"
    run = tether("run", "paper-rng", "--agents", 2, "--out", out, "--summary", tmp_path / "paper-rng.json", "--quiet")
    fresh = rows(run.stdout)
    assert {k: fresh.get(k) for k in SEEDED} == {k: shown[k] for k in SEEDED}
