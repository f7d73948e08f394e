"""The monitor's connectivity check agrees with the shared geometry, on both of its paths."""

import numpy as np
import pytest

from tether import connectivity as checking
from tether import geometry


@pytest.mark.parametrize("robots", [2, 7, 32, 120, 400])
def test_components_and_lambda2_match_geometry(robots, monkeypatch):
    rng = np.random.default_rng(robots)
    for spread in (5.0, 9.0):
        x = rng.uniform(0, np.sqrt(robots) * spread, (robots, 2))
        pairs = geometry.links(x, 13.0)
        for small in (checking.SMALL, 0):
            monkeypatch.setattr(checking, "SMALL", small)
            c = checking.check(0, x, 13.0, None)
            assert c.components == geometry.components(robots, pairs)[0]
            assert c.lambda2 == pytest.approx(geometry.lambda2(robots, pairs), abs=1e-7)
            assert c.links == len(pairs)


def test_broken_links_are_those_of_the_tick_before():
    x = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]])
    first = checking.check(0, x, 13.0, None)
    x[2, 0] = 40.0
    second = checking.check(1, x, 13.0, first.pairs)
    assert second.broken.tolist() == [[1, 2]] and second.components == 2 and second.lambda2 == 0.0
