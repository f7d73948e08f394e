"""`tether run` end to end: real processes, real zenoh sessions on loopback, real MCAP logs."""

import json

import numpy as np
import pytest
from conftest import ROOT, SEEDED, messages, positions, processes_of, tether

from tether.scenario import resolve
from tether.sim import simulate

pytestmark = pytest.mark.process


def test_three_agents_end_to_end_summary_agrees_with_the_log(paper_run):
    out, proc = paper_run.out, paper_run.proc  # paper, --agents 3, --ticks 40 (conftest)
    result = json.loads(paper_run.summary.read_text())
    assert "links_final" in proc.stdout
    for key in (*SEEDED, "wall_seconds", "ticks_per_second", "mcap"):
        assert key in result, key
    assert result["robots"] == 32 and result["ticks"] == 40 and result["states_recorded"] == 41
    # the run counts until the monitor has taken in the final status, too
    assert 0 < result["recorded_ticks_per_second"] <= result["ticks_per_second"] and result["monitor_seconds"] > 0
    assert "recorded_ticks_per_second" in proc.stdout
    assert result["held_steps"] == 0 and result["rejected_messages"] == 0 and result["agents"] == 3
    rows = messages(out, "/monitor/connectivity")
    assert [m.tick for m in rows] == list(range(41))
    assert rows[0].links == result["links_initial"] and rows[-1].links == result["links_final"]
    assert sum(m.breaks for m in rows) == result["link_breaks"] == sum(len(m.broken_links) // 2 for m in rows)
    assert set(result["exit_codes"].values()) == {0}
    assert processes_of("e2e3") == []
    assert result["not_reproducible"] is None and "NOT REPRODUCIBLE" not in proc.stdout  # --deadline none


def test_a_run_that_held_steps_for_lateness_says_it_is_not_the_seed_s(tmp_path):
    """A deadline no agent can meet (10 microseconds) holds robots: the summary, the log's events
    and `tether inspect` say in words that the trajectory is not the seed's."""
    out = tmp_path / "late.mcap"
    proc = tether("run", "paper", "--ticks", 20, "--deadline", "0.00001", "--run", "tight", "--out", out)
    assert "\r" not in proc.stderr and "  tick 20/20  " in proc.stderr  # stderr is no terminal: plain lines
    result = json.loads(out.with_suffix(".json").read_text())
    assert result["held_steps"] > 0 and "the trajectory is not the seed's" in result["not_reproducible"]
    assert "NOT REPRODUCIBLE:" in proc.stdout
    assert "NOT REPRODUCIBLE:" in tether("inspect", out).stdout
    assert any("the trajectory is not the seed's" in m.message for m in messages(out, "/monitor/events"))


@pytest.fixture(scope="module")
def four_agents(tmp_path_factory):
    """The paper scenario with --seed 5 over four agent processes, 30 ticks: its logged positions
    and ticks (read by the test of the split and by the test of the seeds)."""
    out = tmp_path_factory.mktemp("four") / "k4.mcap"
    tether("run", "paper", "--agents", 4, "--ticks", 30, "--seed", 5, "--run", "split4", "--out", out, "--quiet")
    return positions(out)


def test_same_positions_with_one_agent_process_and_with_four(tmp_path, four_agents):
    out = tmp_path / "k1.mcap"
    tether("run", "paper", "--agents", 1, "--ticks", 30, "--seed", 5, "--run", "split1", "--out", out, "--quiet")
    (one, ticks), (four, four_ticks) = positions(out), four_agents
    assert ticks == four_ticks == list(range(31))
    np.testing.assert_array_equal(one, four)
    assert np.abs(one[-1] - one[0]).max() > 0.1  # the robots did move


def test_distributed_run_equals_the_in_process_library_run(tmp_path, exact):
    out = tmp_path / "exact.mcap"
    tether("run", exact, "--agents", 2, "--ticks", 25, "--run", "vslib", "--out", out, "--quiet")
    logged, _ = positions(out)
    reference = simulate(resolve(str(exact)), ticks=25, keep_positions=True).positions
    np.testing.assert_allclose(logged, reference, rtol=0, atol=1e-9)


def test_noisy_distributed_runs_reproduce_the_library_run_exactly(tmp_path, four_agents):
    """--seed is the scenario's seed (the scatter, frames and noise); --noise-seed reseeds the frames
    and noise alone: both reproduce the library bit for bit (--seed: the four agents' run)."""
    np.testing.assert_array_equal(
        four_agents[0], simulate(resolve("paper", seed=5), ticks=30, keep_positions=True).positions
    )
    out = tmp_path / "noise-seed.mcap"
    tether("run", "paper", "--agents", 2, "--ticks", 30, "--noise-seed", 5, "--run", "noisyn", "--out", out, "--quiet")
    logged, _ = positions(out)
    np.testing.assert_array_equal(logged, simulate(resolve("paper"), ticks=30, seed=5, keep_positions=True).positions)
    scatter = resolve("paper").positions
    assert not np.array_equal(resolve("paper", seed=5).positions, scatter)


@pytest.mark.parametrize("name", ["paper-rng", "paper-3d-rng"])
def test_the_travel_scenario_over_the_bus_is_the_library_s_and_travels(tmp_path, name):
    """Mode 'rng' over the bus: the same trajectory as in process, bit for bit, every step audited
    by the rng rule, and the leader at its full speed with the group around it."""
    out, summary = tmp_path / f"{name}.mcap", tmp_path / f"{name}.json"
    tether(
        "run", name, "--agents", 2, "--ticks", 200, "--run", f"bus{name}", "--out", out, "--summary", summary, "--quiet"
    )
    logged, _ = positions(out)
    reference = simulate(resolve(name), ticks=200, keep_positions=True)
    np.testing.assert_array_equal(logged, reference.positions)
    result = json.loads(summary.read_text())
    assert result["violations"] == 0 and result["audited"] == 32 * 200 and result["disconnected_ticks"] == 0
    assert result["leader_path"] == pytest.approx(0.05 * 200, rel=1e-6)  # every step a full one
    assert result["max_leader_lag"] < 2 * 13.0


def test_a_target_scenario_reaches_its_target_and_the_run_reports_the_tick(tmp_path):
    """examples/scenarios/target.toml: the leader heads for (40, 30) and holds still within reach;
    the run reports the tick it arrived (the library's), and the log's events say so."""
    scenario = ROOT / "examples" / "scenarios" / "target.toml"
    library = simulate(resolve(str(scenario)), ticks=1000).summary()["reached"]
    assert [r["target"] for r in library] == [[40.0, 30.0]] and 0 < library[0]["tick"] < 1000
    out, summary = tmp_path / "target.mcap", tmp_path / "target.json"
    shown = tether("run", scenario, "--ticks", 1000, "--run", "target1", "--out", out, "--summary", summary)
    result = json.loads(summary.read_text())
    assert result["reached"] == library and result["disconnected_ticks"] == 0
    assert f"reached                   tick {library[0]['tick']}: target [40.0, 30.0]" in shown.stdout
    events = [m.message for m in messages(out, "/monitor/events")]
    assert any(f"tick {library[0]['tick']}: the leader reached its target [40.0, 30.0]" in e for e in events), events


def test_joins_and_leaves_over_the_bus_are_the_library_s(tmp_path):
    """examples/scenarios/open-group.toml (§VII): robots join and leave while the leader travels;
    `tether run` gives `tether sim`'s positions bit for bit, the same decisions, and the log and
    `tether inspect` report them."""
    scenario = ROOT / "examples" / "scenarios" / "open-group.toml"
    library = simulate(resolve(str(scenario)), keep_positions=True)
    out, summary = tmp_path / "open.mcap", tmp_path / "open.json"
    tether("run", scenario, "--agents", 2, "--run", "open1", "--out", out, "--summary", summary, "--quiet")
    states = messages(out, "/world/state")
    assert [s.tick for s in states] == list(range(121))
    for s in states:
        logged = np.reshape(s.positions, (-1, s.dim)).copy()
        logged[list(s.departed)] = np.nan
        np.testing.assert_array_equal(logged, library.positions[s.tick][: len(logged)])
        assert np.isnan(library.positions[s.tick][len(logged) :]).all()
    result, expected = json.loads(summary.read_text()), library.summary()
    for key in ("robots_start", "robots_end", "joins", "leaves", "refusals", "link_breaks", "disconnected_ticks"):
        assert result[key] == expected[key], key
    assert (result["robots_start"], result["robots_end"], result["joins"], result["leaves"]) == (8, 10, 3, 1)
    assert result["refusals"] == {"departed": 1, "leader": 1, "out_of_range": 1, "unknown_robot": 1}
    assert result["rejected_messages"] == 0 and result["violations"] == 0 and result["held_steps"] == 0
    assert result["unaudited"] == 0
    shown = tether("inspect", out).stdout
    assert "robots start, end    8, 10: 3 joined, 1 left" in shown and "tick 40: leave of robot 7 applied" in shown
    events = [m.message for m in messages(out, "/monitor/events")]
    assert any("tick 10: robot r008 joined the group" in e for e in events), events
