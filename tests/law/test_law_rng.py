"""Mode 'rng' (docs/rng-bound.md): a certified link is no link of the true relative neighbourhood
graph, whatever the sensing errors; every RNG link at t is a link at t + 1, so the group stays
connected; the cap rule admits every step 'safe' does; and the certificates do release links."""

from __future__ import annotations

import math
from itertools import product

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tether import geometry, law
from tether.law import rngbound, rows, safe
from tether.model.sensing import body_frames, observe, to_world
from tether.params import Params
from tether.readings import Readings

P2 = Params(bound="rng")


def rng_links(positions: np.ndarray, d_max: float) -> set[tuple[int, int]]:
    """The true relative neighbourhood graph's edges among the links: no third robot strictly
    closer to both ends than they are to each other."""
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    out = set()
    for i, j in geometry.links(positions, d_max).tolist():
        closer = (
            (np.maximum(d[i], d[j]) < d[i, j]) & (np.arange(len(positions)) != i) & (np.arange(len(positions)) != j)
        )
        if not closer.any():
            out.add((i, j))
    return out


def reading_of(positions: np.ndarray, i: int, params: Params, rng: np.random.Generator, extreme: bool):
    """Robot i's reading in an aligned body frame, its rows' robots, with errors at ±bound
    (`extreme`) or uniform: the rows keep their identities here, for the test's eyes only."""
    dim = positions.shape[1]
    rel = positions - positions[i]
    dist = np.linalg.norm(rel, axis=1)
    others = np.flatnonzero((dist <= params.d_max) & (np.arange(len(positions)) != i))
    draw = (lambda n: rng.choice([-1.0, 1.0], n)) if extreme else (lambda n: rng.uniform(-1, 1, n))
    ranges = np.maximum(0.0, dist[others] + params.range_error * draw(len(others)))
    x = rel[others]
    if dim == 2:
        bearings = (np.arctan2(x[:, 1], x[:, 0]) + params.angle_error * draw(len(others)))[:, None]
    else:
        zenith = np.arccos(np.clip(x[:, 2] / np.maximum(dist[others], 1e-300), -1, 1))
        bearings = np.stack([np.arctan2(x[:, 1], x[:, 0]), zenith], 1) + params.angle_error * np.stack(
            [draw(len(others)), draw(len(others))], 1
        )
    return Readings.one(ranges, bearings.reshape(len(others), dim - 1), dim=dim), others


def kept_of(readings: Readings, params: Params) -> np.ndarray:
    ordered, units, x = rows.ordered(readings)  # rows in the law's order: row a is readings' order[a]
    order = rows.canonical(readings.offsets, readings.ranges, readings.bearings)
    kept = np.empty(len(order), dtype=bool)
    kept[order] = rngbound.certify(ordered, units, x, params)
    return kept


def cloud(rng: np.random.Generator, n: int, dim: int, kind: str, d_max: float) -> np.ndarray:
    """A connected layout: a random cluster, a lattice at spacing exactly d_m, or a chain."""
    if kind == "lattice":
        side = math.ceil(n ** (1 / dim))
        grid = np.array(list(product(range(side), repeat=dim)), float)[:n]
        return grid * (d_max - 0.13)
    if kind == "chain":
        steps = rng.normal(size=(n, dim))
        steps /= np.linalg.norm(steps, axis=1)[:, None]
        return np.cumsum(steps * rng.uniform(0.7, 0.98, (n, 1)) * d_max, axis=0)
    while True:
        points = rng.uniform(0, d_max * n ** (1 / dim) * 0.6, (n, dim))
        if geometry.is_connected(points, d_max):
            return points


@pytest.mark.parametrize("certificate", ["joint", "basic"])
@pytest.mark.parametrize("dim", [2, 3])
def test_a_certified_link_is_no_rng_link_whatever_the_errors(certificate, dim):
    params = Params(bound="rng", certificate=certificate, follower_certificate=certificate)
    rng = np.random.default_rng(dim * 10 + len(certificate))
    certified = 0
    for trial in range(60):
        positions = cloud(rng, int(rng.integers(5, 30)), dim, ["cluster", "lattice", "chain"][trial % 3], params.d_max)
        truth = rng_links(positions, params.d_max)
        for i in range(len(positions)):
            reading, others = reading_of(positions, i, params, rng, extreme=trial % 2 == 0)
            for row in np.flatnonzero(~kept_of(reading, params)):
                certified += 1
                assert tuple(sorted((i, int(others[row])))) not in truth, (trial, i, others[row])
    assert certified > 100  # (the certificates do certify)


def step_all(positions, frames, params, rng, noise, goals=None, leaders=None):
    sensed = observe(positions, frames, params, rng, noise=noise, goals=goals, leaders=leaders)
    return positions + to_world(frames, law.steer(params, sensed.readings).steps)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    dim=st.sampled_from([2, 3]),
    kind=st.sampled_from(["cluster", "lattice", "chain"]),
    gain=st.sampled_from([0.07, 0.5, 3.0]),
    certificates=st.sampled_from([("joint", "none"), ("joint", "joint"), ("basic", "basic")]),
    rule=st.sampled_from(["cap", "safe", "eq3"]),
    noise=st.sampled_from(["extreme", "uniform"]),
)
def test_every_rng_link_survives_the_step_so_the_group_stays_connected(
    seed, dim, kind, gain, certificates, rule, noise
):
    """Theorem R3: RNG_t ⊆ G_{t+1}, for steps of any size (gains up to 3: desired steps of metres),
    errors at ±bound, with a leader pulling anywhere at speed 3."""
    params = Params(
        bound="rng",
        gain=gain,
        leader_speed=3.0,
        certificate=certificates[0],
        follower_certificate=certificates[1],
        step_rule=rule,
    )
    rng = np.random.default_rng(seed)
    positions = cloud(rng, int(rng.integers(4, 24)), dim, kind, params.d_max)
    frames = body_frames(len(positions), dim, "random", rng)
    leaders = np.zeros(len(positions), dtype=bool)
    leaders[0] = True
    for _ in range(8):
        goals = np.zeros_like(positions)
        goals[0] = rng.normal(size=dim)
        goals[0] /= np.linalg.norm(goals[0])
        body = np.einsum("pji,pj->pi", frames, goals)  # the leader's goal in its body frame
        before = rng_links(positions, params.d_max)
        positions = step_all(positions, frames, params, rng, noise, body, leaders)
        after = {tuple(p) for p in geometry.links(positions, params.d_max).tolist()}
        assert before <= after, sorted(before - after)
        assert geometry.is_connected(positions, params.d_max)


def test_the_certificates_release_links_of_a_dense_group():
    """In a group compacted to ~440 links, the joint certificate releases most of a robot's links
    (the lead of docs/rng-bound.md measured ~16% kept), and keeps the nearest always."""
    rng = np.random.default_rng(0)
    positions = rng.uniform(0, 40, (32, 2))
    while not geometry.is_connected(positions, 13.0) or len(geometry.links(positions, 13.0)) < 300:
        positions = rng.uniform(0, 30, (32, 2))
    params = Params(bound="rng", follower_certificate="joint")
    frames = body_frames(32, 2, "aligned", rng)
    sensed = observe(positions, frames, params, rng, noise="extreme")
    ordered, units, x = rows.ordered(sensed.readings)
    kept = rngbound.certify(ordered, units, x, params)
    assert kept.mean() < 0.5
    for b in range(len(ordered)):  # rows are sorted by range: the first is the nearest
        lo, hi = ordered.offsets[b], ordered.offsets[b + 1]
        assert hi == lo or kept[lo]
    alone = rngbound.certify(ordered, units, x, Params(bound="rng"))  # the followers keep every link
    assert alone[~np.repeat(ordered.leaders, ordered.counts)].all()


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 10_000), dim=st.sampled_from([2, 3]), angle=st.sampled_from([0.0, 12.0, 30.0]))
def test_the_cap_admits_every_step_the_safe_rule_admits(seed, dim, angle):
    rng = np.random.default_rng(seed)
    params = Params(angle_error_deg=angle)
    count = int(rng.integers(1, 6))
    ranges = rng.uniform(0.0, params.d_max + params.range_error, count)
    bearings = rng.uniform(-math.pi, math.pi, (count, dim - 1))
    readings = Readings.one(ranges, bearings, dim=dim)
    ordered, units, x = rows.ordered(readings)
    steps = rng.normal(size=(1, dim)) * rng.choice([0.1, 1.0, 4.0])
    kept = np.ones(count, dtype=bool)
    if safe.safe_admits(ordered, x, steps, params, 0.0)[0]:
        assert rngbound.cap_admits(ordered, units, kept, steps, params, 1e-12)[0]


@pytest.mark.parametrize("rule", ["cap", "safe", "eq3"])
def test_the_audit_takes_the_law_s_steps_and_refuses_longer_ones(rule):
    rng = np.random.default_rng(3)
    params = Params(bound="rng", gain=3.0, step_rule=rule)
    positions = cloud(rng, 24, 2, "cluster", params.d_max)
    sensed = observe(positions, body_frames(24, 2, "random", rng), params, rng, noise="uniform")
    decided = law.steer(params, sensed.readings)
    assert law.admissible(params, sensed.readings, decided.steps).all()
    bounded = (decided.bounds < rows.norms(decided.desired) - 1e-6) & (decided.bounds > 0)
    assert bounded.any()
    longer = law.admissible(params, sensed.readings, decided.steps * 1.05 + 1e-3 * np.sign(decided.steps))
    assert not longer[bounded].all()
