"""tether.conformance on the law and on deliberately broken laws: the steering contract on random
batches of every mode and cost, each contract clause caught when a law breaks it, and Theorem 1 /
Remark 1 as properties of whole runs (strict and safe keep every link, 2D and 3D, with every
sensing error at its bound, on random connected groups, on the deadlock lattice at exactly d_m,
on trees whose edges are exactly d_m or d_max long; the check catches a mode that breaks links)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from law_strategies import batches, params, reading2

from tether import geometry, law
from tether.conformance import check_connected, check_determinism, check_links_kept, check_steering_contract, run
from tether.law import Decisions
from tether.law.steps import limit
from tether.params import Params
from tether.readings import Readings
from tether.scenario import Scenario, builtin, lattice, scatter
from tether.sim import simulate

P = Params()
CONTRACT = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
PROPERTY = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------- the contract on the law


@pytest.mark.parametrize("dim", [2, 3])
@CONTRACT
@given(data=st.data(), seed=st.integers(0, 1000))
def test_the_law_keeps_the_steering_contract(dim, data, seed):
    check_steering_contract(law.steer, data.draw(params(costs=("gradient",))), data.draw(batches(dim, size=8)), seed)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("cost", ["exact", "farthest"])
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), seed=st.integers(0, 1000))
def test_the_law_keeps_the_steering_contract_with_the_exact_costs(dim, cost, data, seed):
    p = data.draw(params(costs=(cost,)))
    check_steering_contract(law.steer, p, data.draw(batches(dim, most=5, size=5)), seed)


@pytest.mark.parametrize("dim", [2, 3])
@CONTRACT
@given(data=st.data())
def test_the_law_keeps_the_steering_contract_at_the_edges_and_in_corners(dim, data):
    p = data.draw(params(bounds=("corner", "corner-all", "safe"), costs=("gradient",)))
    readings = data.draw(st.one_of(batches(dim, size=6, edges=True), batches(dim, size=6, clustered=True)))
    check_steering_contract(law.steer, p, readings)


# ---------------------------------------------------------------- broken laws are caught


def altered(change):
    """A steer whose steps are change(params, readings, decisions) instead of the law's."""

    def steer(params, readings, corners=False):
        good = law.steer(params, readings, corners)
        return Decisions(
            np.asarray(change(params, readings, good), dtype=float), good.desired, good.bounds, good.corners
        )

    return steer


# followers with two or more neighbours, whose eq. 14 step is cut by eq. 3 (large gain)
AT_THE_BOUND = Readings.concat(
    [
        reading2([12.0, 12.0, 12.0], [0.0, 120.0, 270.0]),
        reading2([10.0, 11.5], [20.0, 75.0]),
        reading2([3.0, 12.5, 7.0], [-40.0, 100.0, 170.0]),
    ],
    2,
)
BOUNDED = Params(gain=1.0)


def test_the_law_passes_on_the_hand_made_batch():
    check_steering_contract(law.steer, BOUNDED, AT_THE_BOUND)
    assert (np.linalg.norm(law.steer(BOUNDED, AT_THE_BOUND).steps, axis=1) > 0.1).all()


def test_a_law_that_doubles_every_step_is_caught():
    with pytest.raises(AssertionError, match="admissible step"):
        check_steering_contract(altered(lambda p, r, d: 2.0 * d.steps), BOUNDED, AT_THE_BOUND)


def test_a_law_that_depends_on_the_order_of_the_rows_is_caught():
    def listed(p, r, d):  # shorter steps (still admissible) by the order the rows are listed in
        place = np.arange(len(r.ranges)) - np.repeat(r.starts, r.counts)
        weight = np.bincount(r.owners, weights=place * r.bearings[:, 0], minlength=len(r))
        return d.steps * (0.5 + 0.25 * np.sin(weight))[:, None]

    for seed in range(3):  # (one shuffle per check: any reordering of any reading must show)
        with pytest.raises(AssertionError, match="independent of the order of the rows"):
            check_steering_contract(altered(listed), BOUNDED, AT_THE_BOUND, seed=seed)


def test_a_law_that_depends_on_the_batch_is_caught():
    def crowded(p, r, d):  # a robot in a crowd of readings steps a little shorter
        return d.steps * (1.0 - 0.01 * (len(r) > 1))

    with pytest.raises(AssertionError, match="the same alone as in a batch"):
        check_steering_contract(altered(crowded), BOUNDED, AT_THE_BOUND)

    def by_position(p, r, d):  # the reading's place in the batch matters
        return d.steps * (1.0 - 0.01 * np.arange(len(r)) / max(len(r), 1))[:, None]

    with pytest.raises(AssertionError, match="the same alone as in a batch"):
        check_steering_contract(altered(by_position), BOUNDED, AT_THE_BOUND)


def test_a_law_that_depends_on_the_split_of_the_batch_is_caught():
    """Alone and in the whole batch it is right; in a part of two or more readings it is not."""

    def parts(p, r, d):
        whole = len(r) == len(AT_THE_BOUND) + 1
        return d.steps if len(r) == 1 or whole else 0.9 * d.steps

    batch = Readings.concat([AT_THE_BOUND, reading2([11.0, 9.0], [5.0, 60.0])], 2)
    with pytest.raises(AssertionError, match="splitting the batch"):
        check_steering_contract(altered(parts), BOUNDED, batch, seed=3)


def test_a_nondeterministic_law_is_caught():
    rng = np.random.default_rng(0)
    with pytest.raises(AssertionError, match="deterministic"):
        check_steering_contract(altered(lambda p, r, d: d.steps * rng.uniform(0.5, 1.0)), BOUNDED, AT_THE_BOUND)


def test_a_lone_follower_that_moves_is_caught():
    lone = Readings.concat([reading2([], []), reading2([12.0], [0.0])], 2)
    with pytest.raises(AssertionError, match="admissible step"):  # the audit holds a lone follower at 0 first
        check_steering_contract(altered(lambda p, r, d: d.steps + 1e-3 * (r.counts == 0)[:, None]), P, lone)


def test_a_law_over_v_max_is_caught():
    fast = Params(gain=1.0, v_max=0.05)
    with pytest.raises(AssertionError, match="v_max"):
        check_steering_contract(altered(lambda p, r, d: limit(d.desired, d.bounds)), fast, AT_THE_BOUND)


def test_a_law_with_non_finite_or_misshapen_steps_is_caught():
    with pytest.raises(AssertionError, match="finite step"):
        check_steering_contract(altered(lambda p, r, d: d.steps * np.nan), BOUNDED, AT_THE_BOUND)
    with pytest.raises(AssertionError, match="shape"):
        check_steering_contract(altered(lambda p, r, d: d.steps[:, :1]), BOUNDED, AT_THE_BOUND)


def test_a_law_that_is_not_rotation_equivariant_is_caught():
    def world_frame(p, r, d):  # a fixed body-frame nudge, kept within the bound
        return limit(d.steps * 0.5 + np.array([1e-3, 0.0]), d.bounds)

    with pytest.raises(AssertionError, match="rotation-equivariant"):
        check_steering_contract(altered(world_frame), BOUNDED, AT_THE_BOUND)


def test_a_law_that_ignores_the_bound_breaks_links_and_is_caught():
    greedy = altered(lambda p, r, d: d.desired * 20.0)
    with pytest.raises(AssertionError, match="broke at tick"):
        check_links_kept(greedy, builtin("paper"), ticks=20, noise="extreme")
    with pytest.raises(AssertionError, match="admissible step"):
        check_steering_contract(greedy, BOUNDED, AT_THE_BOUND)


# ---------------------------------------------------------------- Theorem 1 / Remark 1 as properties


@st.composite
def groups(draw, dim, bound, gains=(0.07,), most_robots=16):
    robots = draw(st.integers(3, most_robots))
    most = robots * (robots - 1) // 2
    links = draw(st.integers(robots - 1, max(robots - 1, most // 2)))
    seed = draw(st.integers(0, 10_000))
    p = Params(
        bound=bound,
        cost=draw(st.sampled_from(["gradient", "exact", "farthest"])),
        gain=draw(st.sampled_from(gains)),
        leader_speed=draw(st.sampled_from([0.3, 3.0, 10.0])),
    )
    positions = scatter(robots, links, dim, p.d_max, seed)
    leader = draw(st.one_of(st.none(), st.integers(0, robots - 1)))
    heading = draw(st.lists(st.floats(-1, 1), min_size=dim, max_size=dim).filter(lambda v: np.linalg.norm(v) > 0.1))
    return Scenario("prop", dim, p, positions, leader=leader, heading=heading, seed=seed)


EDGE = st.sampled_from([P.d_m, P.d_max, P.d_max * (1 - 1e-12), P.d_m + P.range_error / 2, 12.0, 9.0])


@st.composite
def trees_at_the_edge(draw, dim, bound):
    """Trees whose edges are exactly d_m or d_max long (or just inside): every robot starts with
    at least one neighbour at the limit."""
    robots = draw(st.integers(3, 10))
    points = [np.zeros(dim)]
    for k in range(1, robots):
        parent = points[draw(st.integers(0, k - 1))]
        raw = np.array(
            draw(st.lists(st.floats(-1, 1), min_size=dim, max_size=dim).filter(lambda v: np.linalg.norm(v) > 0.2))
        )
        length = draw(EDGE)
        offset = length * raw / np.linalg.norm(raw)
        while not len(geometry.links(np.array([parent, parent + offset]), length)):
            offset = offset * (1 - 2.0**-52)  # rounding must not push it past the limit, as geometry.links sees it
        points.append(parent + offset)
    positions = np.array(points)
    assume(
        len(np.unique(positions, axis=0)) == robots
        and np.linalg.norm(positions[:, None] - positions[None], axis=2)[np.triu_indices(robots, 1)].min() > 1e-6
    )
    p = Params(
        bound=bound, gain=draw(st.sampled_from([0.07, 0.5, 2.0])), leader_speed=draw(st.sampled_from([3.0, 30.0]))
    )
    return Scenario(
        "edge",
        dim,
        p,
        positions,
        leader=draw(st.integers(0, robots - 1)),
        heading=np.eye(dim)[draw(st.integers(0, dim - 1))],
        seed=draw(st.integers(0, 1000)),
        body_frames=draw(st.sampled_from(["random", "aligned"])),
    )


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_strict_keeps_every_link(dim, data):
    check_links_kept(law.steer, data.draw(groups(dim, "strict")), ticks=12, noise="extreme")


def test_strict_keeps_every_link_on_the_deadlock_lattice_at_exactly_d_m():
    p = Params(bound="strict")
    for noise in ("extreme", "uniform"):
        s = Scenario("lattice", 2, p, lattice(4, 5, p.d_m), leader=0, seed=3)
        check_links_kept(law.steer, s, ticks=40, noise=noise)


def test_strict_keeps_every_link_with_pairs_just_inside_d_max():
    p = Params(bound="strict")
    chain = np.array([[k * (p.d_max - 1e-9), 0.0] for k in range(6)])
    s = Scenario("chain", 2, p, chain, leader=5, heading=[1.0, 0.0], seed=1)
    check_links_kept(law.steer, s, ticks=30, noise="extreme")
    check_connected(law.steer, s, ticks=30, noise="extreme")


@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_safe_keeps_every_link(dim, data):
    scenario = data.draw(groups(dim, "safe", gains=(0.07, 0.5), most_robots=12))
    check_links_kept(law.steer, scenario, ticks=15, noise="extreme")


@pytest.mark.parametrize("bound", ["safe", "strict"])
@pytest.mark.parametrize("dim", [2, 3])
@PROPERTY
@given(data=st.data())
def test_every_link_is_kept_from_neighbours_at_the_limit(dim, bound, data):
    check_links_kept(law.steer, data.draw(trees_at_the_edge(dim, bound)), ticks=15, noise="extreme")


@pytest.mark.parametrize("dim", [2, 3])
def test_safe_keeps_every_link_on_lattices_at_exactly_d_m_and_d_max(dim):
    for spacing, speed in ((P.d_m, 30.0), (P.d_max, 3.0)):
        p = Params(bound="safe", gain=0.5, leader_speed=speed)
        layers = 2 if dim == 3 else None
        s = Scenario("lattice", dim, p, lattice(3, 4, spacing, layers), leader=5, heading=np.eye(dim)[1], seed=3)
        check_links_kept(law.steer, s, ticks=25, noise="extreme")


def test_the_check_catches_a_mode_that_breaks_links():
    """The property is not vacuous: the corner relaxation does break links on the paper's start."""
    s = builtin("paper", bound="corner")
    with pytest.raises(AssertionError, match="broke at tick"):
        check_links_kept(law.steer, s, ticks=300, noise="uniform")


# ---------------------------------------------------------------- determinism of whole runs


def trail(scenario, ticks, seed):
    return simulate(scenario, ticks, seed, keep_positions=True).positions


def test_runs_are_deterministic_for_a_seed():
    check_determinism(trail, builtin("paper"), ticks=40, seed=4)
    check_determinism(trail, builtin("paper-3d"), ticks=20, seed=4)


def test_the_determinism_check_catches_a_random_run_and_a_seed_that_does_nothing():
    rng = np.random.default_rng(1)

    def jittery(scenario, ticks, seed):
        return trail(scenario, ticks, seed) + rng.normal(scale=1e-12)

    with pytest.raises(AssertionError, match="differ"):
        check_determinism(jittery, builtin("paper"), ticks=5, seed=4)
    with pytest.raises(AssertionError, match="no effect"):
        check_determinism(lambda s, t, seed: trail(s, t, 4), builtin("paper"), ticks=5, seed=4)


def test_the_run_of_the_law_is_the_simulator_s():
    s = builtin("paper-3d")
    np.testing.assert_array_equal(run(law.steer, s, 10, seed=2), trail(s, 10, 2))
