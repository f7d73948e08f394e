"""The paper's scenarios, in process: the deadlock of §IV and the 32-robot run of §VI."""

import numpy as np
import pytest

from tether.scenario import builtin
from tether.sim import simulate


def displacement(result):
    return np.linalg.norm(result.positions - result.positions[0], axis=2)


def test_deadlock_lattice_does_not_move_under_eq3():
    result = simulate(builtin("deadlock", bound="strict"), ticks=100, keep_positions=True)
    assert displacement(result).max() == 0.0
    assert result.links == [33] * 101


def test_deadlock_lattice_corner_robots_move_under_eq10():
    scenario = builtin("deadlock", bound="corner")
    result = simulate(scenario, ticks=100, keep_positions=True, corners=True)
    moved_first = np.flatnonzero(displacement(result)[1] > 0)
    # the corner robots of Fig. 3 are the lattice's convex-hull vertices and edge robots whose
    # neighbours all lie in a sector narrower than 180° − Δθ
    assert len(moved_first) == result.corners[0] > 0
    assert len(moved_first) < scenario.robots
    assert result.tally.disconnected_ticks == 0


@pytest.mark.slow
def test_paper_run_stays_connected_and_compacts_like_fig6():
    result = simulate(builtin("paper"))
    links = np.array(result.links)
    assert len(links) == 4634 and links[0] == 167
    assert result.tally.disconnected_ticks == 0
    assert links[130] > 1.4 * links[0]
    assert (links[:400] > 400).any()
    assert 400 <= links[-1] <= 470
