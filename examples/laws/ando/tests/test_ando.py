"""Ando et al.'s rule: tether's conformance check, the paper's step limit, and no link lost."""

import numpy as np
from tether_law_ando import limit

from tether import conformance, laws
from tether.params import Params
from tether.readings import Readings
from tether.scenario import builtin
from tether.sim import simulate


def test_conformance():
    conformance.check_law("tether_law_ando:ando")


def test_two_robots_meet_halfway():
    """Two robots that see each other move to their midpoint (the smallest circle's centre)."""
    chosen = laws.choose("tether_law_ando:ando")
    step = chosen.steps(Params(), Readings.one([6.0], [[0.5]]))[0]
    assert np.allclose(step, 3.0 * np.array([np.cos(0.5), np.sin(0.5)]))


def test_the_limit_keeps_the_midpoint_disk():
    """After a move of l_j along the direction, R is on the disk of diameter V about the midpoint."""
    rng = np.random.default_rng(1)
    for _ in range(100):
        x = rng.uniform(-5, 5, size=(1, 2))
        u = rng.normal(size=2)
        u /= np.linalg.norm(u)
        length = limit(x, u, 12.0)
        assert np.isclose(np.linalg.norm(length * u - x[0] / 2), 6.0)


def test_no_link_lost_without_errors():
    scenario = builtin("paper", law="tether_law_ando:ando", ticks=100, noise="none", leader_speed=0.05)
    assert sum(simulate(scenario).breaks) == 0
