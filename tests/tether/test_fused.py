"""The fused tick (tether.fused) against the composed one (observation, steer, transition):
the same trajectory bit for bit, and the same corner counts, in every mode it covers."""

from pathlib import Path

import pytest

from tether import fused
from tether.params import Params
from tether.scenario import resolve
from tether.sim import simulate


@pytest.mark.parametrize(
    "name, overrides, ticks",
    [
        ("paper", {}, 120),
        ("paper", {"bound": "strict", "noise": "extreme"}, 60),
        ("paper", {"bound": "corner-all", "v_max": 0.05}, 60),
        ("deadlock", {}, 60),
        ("large", {"robots": 300, "noise": "none"}, 20),
        (
            str(Path(__file__).resolve().parents[2] / "examples" / "scenarios" / "open-group.toml"),
            {"bound": "corner"},
            120,
        ),
    ],
    ids=["paper", "strict-extreme", "corner-all-vmax", "deadlock", "large", "open-group"],
)
def test_the_fused_tick_is_the_composed_one_bit_for_bit(name, overrides, ticks):
    scenario = resolve(name, **overrides)
    assert fused.eligible(scenario.params, scenario.dim)
    fast = simulate(scenario, ticks=ticks, keep_positions=True, corners=True)
    slow = simulate(scenario, ticks=ticks, keep_positions=True, corners=True, fuse=False)
    assert fast.positions is not None and slow.positions is not None
    assert fast.positions.tobytes() == slow.positions.tobytes()
    assert fast.corners == slow.corners and fast.links == slow.links
    assert [d.to_json() for d in fast.decisions] == [d.to_json() for d in slow.decisions]  # (joins, leaves: §VII)


def test_only_the_scalar_gradient_laws_in_2d_are_fused():
    assert fused.eligible(Params(bound="corner"), 2)
    assert not fused.eligible(Params(bound="rng"), 2)
    assert not fused.eligible(Params(bound="safe"), 2)
    assert not fused.eligible(Params(cost="exact"), 2)
    assert not fused.eligible(Params(bound="corner"), 3)
