"""The benchmark suite runs end to end and writes what docs/performance.md reads (no speed is
asserted here: figures belong to `make bench`)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.process
def test_a_quick_bench_measures_every_variant_and_writes_its_tables(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "bench", "--sizes", "32", "--repeats", "1", "--quick", "--out", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    (row,) = json.loads((tmp_path / "bench.json").read_text())["results"]
    assert row["robots"] == 32 and row["complete"], proc.stderr[-2000:]
    for variant in ("tether", "lean", "bare", "ceiling", "floor"):
        (run,) = row["runs"][variant]
        assert run["ticks"] == row["ticks"] == 100 and run["ticks_per_second"] > 0
    assert row["runs"]["bare"][0]["held_steps"] == 0 and row["runs"]["bare"][0]["world_cpu_ms_per_tick"] > 0
    assert all(v > 0 for v in row["cpu_ms_per_tick"].values())
    assert row["bare_over_ceiling"] == pytest.approx(row["bare_ticks_per_second"] / row["ceiling_ticks_per_second"])
    (work,) = row["runs"]["work"]
    assert work["ticks"] == 100 and work["audited"] == 32 * 100 and row["work_ms_per_tick"]["work_ms_per_tick"] > 0
    assert 0 < row["bound"]["bound"] <= 1 and row["tether_over_bound"] == pytest.approx(
        row["tether_over_ceiling"] / row["bound"]["bound"]
    )
    (sim,) = row["runs"]["sim"]  # `tether sim` as the command runs it
    assert sim["ticks"] == 100 and row["sim_ticks_per_second"] == sim["ticks_per_second"] > 0
    assert 0 <= row["monitor_lag_max"] <= 8 and row["monitor_wait_ms_per_tick"] >= 0  # the world's --monitor-lag
    assert row["peak_rss_mb"]["world"] > 0 and row["peak_rss_mb"]["monitor"] > 0 and row["peak_rss_mb"]["agent"] > 0
    if row["runs"]["lean_ceiling"]:  # ../shared/bench/ceiling, where this machine has it
        assert row["tether_over_lean_ceiling"] == pytest.approx(
            row["tether_ticks_per_second"] / row["lean_ceiling_ticks_per_second"]
        )
    table = (tmp_path / "bench.md").read_text()
    assert "bare ÷ ceiling" in table and "| 32 | 100 |" in table and "tether ÷ bound" in table
    assert "tether ÷ lean ceiling" in table and "monitor RSS MB/tick" in table
