"""bench/work.py: tether's own work per tick, in one process, and the bound it puts on tether ÷ ceiling."""

import pytest

from bench import work


def test_the_work_runs_every_role_on_every_robot_and_audits_every_step():
    result = work.run(32, 2, 6)
    roles = result["cpu_ms_per_tick"]
    assert set(roles) == {"world", "judging", "monitor", "a0", "a1", "a0-encoding", "a1-encoding"}
    assert all(v > 0 for v in roles.values())
    assert result["audited"] == 32 * 6 and result["violations"] == result["held_steps"] == result["rejected"] == 0
    assert result["work_ms_per_tick"] == pytest.approx(sum(roles.values()), abs=1e-3)
    assert result["work_ms_per_tick"] == pytest.approx(
        result["world_ms_per_tick"] + result["agents_ms_per_tick"] + roles["monitor"], abs=1e-3
    )
    # the critical path: the world's own steps and the slower agent's decoding and steering
    assert result["critical_ms_per_tick"] == pytest.approx(roles["world"] + max(roles["a0"], roles["a1"]), abs=1e-3)
    assert result["mcap_bytes_per_tick"] > 0


def test_three_agents_share_the_robots():
    result = work.run(32, 3, 3)
    assert {"a0", "a1", "a2"} <= set(result["cpu_ms_per_tick"]) and result["audited"] == 32 * 3


def test_the_bound_is_the_tighter_of_time_and_cpu():
    # a 2 ms ceiling tick on 1 ms of CPU; 2 ms of work, 1 ms of it on the critical path
    w = {"work_ms_per_tick": 2.0, "critical_ms_per_tick": 1.0}
    c = {"ticks_per_second": 500.0, "cpu_ms_per_tick": 1.0}
    b = work.bounds(w, c, cores=2)
    assert b["by_time"] == pytest.approx(2 / 3, abs=1e-3)  # a tick of at least 2 + 1 ms
    assert b["by_cpu"] == pytest.approx(4 / 3, abs=1e-3)  # 2 cores / 3 ms a tick = 667 ticks/s
    assert b["bound"] == b["by_time"]
    assert work.bounds(w, c, cores=1)["bound"] == pytest.approx(2 / 3, abs=1e-3)  # 333 ticks/s: both 2/3
    assert work.bounds({"work_ms_per_tick": 6.0, "critical_ms_per_tick": 1.0}, c, cores=2)["bound"] == pytest.approx(
        4 / 7, abs=1e-3
    )  # CPU: 2 cores / 7 ms = 286 ticks/s of the ceiling's 500
    assert work.bounds({"work_ms_per_tick": 0.0, "critical_ms_per_tick": 0.0}, c, cores=64)["bound"] == 1.0
