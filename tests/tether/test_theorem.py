"""Theorem 1 / Remark 1 as a property: under eq. 3 (`strict`) no link present at tick t is
missing at t + 1, whatever the connected start, with every sensing error at its bound."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tether.conformance import check_determinism, check_links_kept
from tether.params import Params
from tether.scenario import Scenario, builtin, lattice, scatter

PROPERTY = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def groups(draw, dim):
    robots = draw(st.integers(3, 18))
    most = robots * (robots - 1) // 2
    links = draw(st.integers(robots - 1, max(robots - 1, most // 2)))
    seed = draw(st.integers(0, 10_000))
    cost = draw(st.sampled_from(["gradient", "exact", "farthest"]))
    leader = draw(st.one_of(st.none(), st.integers(0, robots - 1)))
    params = Params(bound="strict", cost=cost, leader_speed=draw(st.sampled_from([0.3, 3.0, 10.0])))
    positions = scatter(robots, links, dim, params.d_max, seed)
    heading = draw(st.lists(st.floats(-1, 1), min_size=dim, max_size=dim).filter(lambda v: np.linalg.norm(v) > 0.1))
    return Scenario("prop", dim, params, positions, leader=leader, heading=heading, seed=seed)


@PROPERTY
@given(groups(2))
def test_strict_keeps_every_link_2d(scenario):
    check_links_kept(scenario, ticks=12, noise="extreme")


@PROPERTY
@given(groups(3))
def test_strict_keeps_every_link_3d(scenario):
    check_links_kept(scenario, ticks=12, noise="extreme")


def test_strict_keeps_every_link_on_the_deadlock_lattice_at_exactly_d_m():
    params = Params(bound="strict")
    for noise in ("extreme", "uniform"):
        s = Scenario("lattice", 2, params, lattice(4, 5, params.d_m), leader=0, seed=3)
        check_links_kept(s, ticks=40, noise=noise)


def test_strict_keeps_every_link_with_pairs_just_inside_d_max():
    params = Params(bound="strict")
    chain = np.array([[k * (params.d_max - 1e-9), 0.0] for k in range(6)])
    s = Scenario("chain", 2, params, chain, leader=5, heading=[1.0, 0.0], seed=1)
    check_links_kept(s, ticks=30, noise="extreme")


def test_the_check_catches_a_mode_that_breaks_links():
    """The property is not vacuous: the corner relaxation does break links on the paper's start."""
    s = builtin("paper", bound="corner")
    try:
        check_links_kept(s, ticks=300, noise="uniform")
    except AssertionError as exc:
        assert "broke at tick" in str(exc)
    else:
        raise AssertionError("corner mode kept every link for 300 ticks: the check may be vacuous")


def test_runs_are_deterministic_for_a_seed():
    check_determinism(builtin("paper"), ticks=40, seed=4)
    check_determinism(builtin("paper-3d"), ticks=20, seed=4)
