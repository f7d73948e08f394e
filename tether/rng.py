"""Random streams keyed by (seed, purpose, tick): the noise of tick k depends on the seed and k
alone, so a run resumed at tick k draws exactly what the uninterrupted run drew."""

from __future__ import annotations

import numpy as np

SENSING = 0
FRAMES = 1
GENERATOR = 2


def stream(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=tuple(key)))


def sensing(seed: int, tick: int) -> np.random.Generator:
    """The measurement-noise and shuffle stream of one tick."""
    return stream(seed, SENSING, tick)
