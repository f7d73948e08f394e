"""The baseline law passes tether's conformance check, and without a bound it breaks links."""

import numpy as np

from tether import conformance, laws
from tether.params import Params
from tether.readings import Readings
from tether.scenario import builtin
from tether.sim import simulate


def test_conformance():
    conformance.check_law("tether_law_gradient:gradient")


def test_follower_climbs_the_gradient():
    chosen = laws.choose("tether_law_gradient:gradient", {"speed": 10.0})
    params = Params()
    step = chosen.steps(params, Readings.one([12.0], [[0.0]]))[0]
    assert np.allclose(step, [2 * params.gain * (12.0 - params.d0), 0.0])


def test_it_breaks_links():
    scenario = builtin("paper", law="tether_law_gradient:gradient", ticks=300, leader_speed=0.3)
    assert sum(simulate(scenario).breaks) > 0
