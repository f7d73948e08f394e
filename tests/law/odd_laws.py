"""Laws for the plug-in tests: good ones, and ones that break the paper's assumptions or crash.
Loaded as `odd_laws:NAME` (pytest puts this folder on sys.path; process tests set PYTHONPATH)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from tether.laws import law, positions


def _centroid(readings, params, own):
    """Toward the mean of the neighbours' positions, at most 0.2 (a conforming law)."""
    x = positions(readings)
    steps = np.zeros((len(readings), readings.dim))
    np.add.at(steps, readings.owners, x)
    counts = np.maximum(readings.counts, 1)[:, None]
    steps = (0.1 if own is None else own.gain) * steps / counts
    lengths = np.linalg.norm(steps, axis=1)
    over = lengths > 0.2
    steps[over] *= (0.2 / lengths[over])[:, None]
    return steps


@dataclass(frozen=True)
class Gain:
    gain: float = 0.1
    rounds: int = 1

    def __post_init__(self) -> None:
        if not self.gain > 0:
            raise ValueError(f"gain must be > 0, got {self.gain}")


@law(parameters=Gain, speed_cap=lambda params, own: 0.2)
def centroid(readings, params, own):
    return _centroid(readings, params, own)


def plain(readings, params, own):
    """A plain function, no Law around it."""
    return _centroid(readings, params, own)


def east(readings, params, own):
    """Peeks at a global frame: every robot steps along its body frame's +x, whatever it senses."""
    steps = np.zeros((len(readings), readings.dim))
    steps[:, 0] = 0.1
    return steps


def first_row(readings, params, own):
    """Depends on row order: toward the first neighbour listed."""
    x = positions(readings)
    steps = np.zeros((len(readings), readings.dim))
    filled = readings.filled
    steps[filled] = 0.01 * x[readings.starts[filled]]
    return steps


def nan_alone(readings, params, own):
    """NaN for a robot that senses no one (0 / 0)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return _centroid(readings, params, own) * (readings.counts / readings.counts)[:, None]


@law(speed_cap=lambda params, own: 0.01)
def too_fast(readings, params, own):
    """Declares a cap of 0.01 and steps up to 0.2."""
    return _centroid(readings, params, own)


_calls = {"flaky": 0, "nan": 0, "slow": 0}


def flaky(readings, params, own):
    """Raises on every 5th call."""
    _calls["flaky"] += 1
    if _calls["flaky"] % 5 == 3:
        raise RuntimeError("a bug in the law")
    return _centroid(readings, params, own)


def nan_sometimes(readings, params, own):
    """NaN in every row on every 4th call."""
    _calls["nan"] += 1
    steps = _centroid(readings, params, own)
    if _calls["nan"] % 4 == 2:
        steps[:] = np.nan
    return steps


def slow(readings, params, own):
    """Sleeps 1.2 s on its 4th call."""
    _calls["slow"] += 1
    if _calls["slow"] == 4:
        time.sleep(1.2)
    return _centroid(readings, params, own)


def wrong_shape(readings, params, own):
    return np.zeros((len(readings) + 1, readings.dim))


not_a_law = 3


def jitter(readings, params, own):
    """Not deterministic: a random nudge on every call."""
    return _centroid(readings, params, own) + np.random.default_rng().normal(0, 1e-3, (len(readings), readings.dim))


_chaos = {"calls": 0}


def chaos(readings, params, own):
    """Every fault in turn: raises on call 3, NaN on call 6, wrong shape on call 9, sleeps 1.5 s on
    call 12; otherwise `centroid`."""
    _chaos["calls"] += 1
    n = _chaos["calls"]
    if n == 3:
        raise RuntimeError("a bug in the law")
    steps = _centroid(readings, params, own)
    if n == 6:
        steps[0] = np.nan
    if n == 9:
        return steps[:-1]
    if n == 12:
        time.sleep(1.5)
    return steps


def forever(readings, params, own):
    """Never returns (sleeps an hour)."""
    time.sleep(3600)
