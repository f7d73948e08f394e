"""bench/group.py, the open group's scale rows: its plan, its TOML and its rates (pure), and the
whole bench in its quick mode over the bus and in process (no speed is asserted: figures belong
to `make bench`)."""

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from bench import group
from tether.scenario import from_dict
from tether.sim import simulate

ROOT = Path(__file__).resolve().parents[2]


def test_requests_are_spread_as_evenly_as_whole_numbers_go():
    assert group.spread(5, 2).tolist() == [2, 3] and group.spread(500, 200).sum() == 500
    assert set(group.spread(500, 200).tolist()) == {2, 3} and group.spread(0, 3).tolist() == [0, 0, 0]


def test_the_plans_toml_is_the_same_scenario_and_every_request_is_applied():
    data = group.plan(robots=24, before=3, during=6, after=3, joins=7, leaves=5)
    again = from_dict(tomllib.loads(group.toml(data)))
    scenario = from_dict(data)
    np.testing.assert_array_equal(again.positions, scenario.positions)
    assert [(t, p.tolist()) for t, p in again.joins] == [(t, p.tolist()) for t, p in scenario.joins]
    assert again.leaves == scenario.leaves and again.params == scenario.params and again.ticks == 12
    summary = simulate(again).summary()
    assert (summary["joins"], summary["leaves"], summary["refusals"]) == (7, 5, {})
    assert summary["robots_end"] == 24 + 7 - 5 and summary["disconnected_ticks"] == 0


def test_rates_before_during_and_after_come_from_each_ticks_time():
    times = {t: 0.1 * t for t in range(5)} | {5: 1.0} | {t: 1.0 + 0.2 * (t - 5) for t in range(6, 12)}
    r = group.rates(times, before=5, during=1, after=5)
    assert r["before"] == pytest.approx(10.0) and r["after"] == pytest.approx(5.0)
    assert r["first_request_tick_seconds"] == pytest.approx(0.6) and r["during"] is None
    assert r["after_over_before"] == pytest.approx(0.5) and r["tick_seconds_before_median"] == pytest.approx(0.1)


@pytest.mark.process
def test_a_quick_group_bench_measures_both_rows_over_the_bus_and_in_process(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "bench.group", "--quick", "--out", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = {r["row"]: r for r in json.loads((tmp_path / "group.json").read_text())["rows"]}
    assert set(rows) == {"churn", "burst"}
    for row in rows.values():
        for mode in ("sim", "bus"):
            r = row[mode]
            assert (r["joins"], r["leaves"], r["refusals"]) == (row["joins"], row["leaves"], {}), (mode, r)
            assert r["disconnected_ticks"] == 0 and r["before"] > 0 and r["after"] > 0
            assert r["first_request_tick_seconds"] > 0 and r["after_over_before"] == pytest.approx(
                r["after"] / r["before"]
            )
    assert rows["churn"]["sim"]["during"] > 0 and rows["churn"]["bus"]["during_over_before"] > 0
    assert rows["burst"]["bus"]["world_regroup_seconds"] > 0 and rows["burst"]["bus"]["phase"] == "done"
    assert len(rows["churn"]["bus"]["agents_cpu_seconds"]) == 2 and rows["churn"]["bus"]["world_cpu_seconds"] > 0
