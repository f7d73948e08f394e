import numpy as np
import pytest

from tether import geometry, rng
from tether.model.sensing import body_frames, observe, to_body, to_world
from tether.params import Params


def cartesian(ranges, bearings):
    if bearings.shape[1] == 1:
        return ranges[:, None] * np.stack([np.cos(bearings[:, 0]), np.sin(bearings[:, 0])], 1)
    phi, theta = bearings[:, 0], bearings[:, 1]
    return ranges[:, None] * np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)


@pytest.mark.parametrize("dim", [2, 3])
def test_exact_sensing_recovers_body_frame_relative_positions(dim):
    params = Params(range_error=0.0, angle_error_deg=0.0)
    x = np.random.default_rng(1).uniform(0, 30, (40, dim))
    frames = body_frames(40, dim, "random", np.random.default_rng(2))
    obs = observe(x, frames, params, np.random.default_rng(3))
    pairs = geometry.links(x, params.d_max)
    degree = np.bincount(pairs.ravel(), minlength=40)
    for i in range(40):
        r = obs.readings.reading(i)
        assert len(r.ranges) == degree[i]
        seen = to_world(np.repeat(frames[i][None], len(r.ranges), 0), cartesian(r.ranges, r.bearings))
        neighbours = pairs[(pairs == i).any(1)]
        others = np.where(neighbours[:, 0] == i, neighbours[:, 1], neighbours[:, 0])
        truth = x[others] - x[i]

        # unordered comparison: readings carry no identities
        def order(v):
            return np.lexsort(np.round(v, 6).T[::-1])

        np.testing.assert_allclose(seen[order(seen)], truth[order(truth)], atol=1e-9)


@pytest.mark.parametrize("dim", [2, 3])
def test_errors_are_uniform_within_their_bounds(dim):
    params = Params()
    x = np.zeros((2, dim))
    x[1, 0], x[1, 1] = 6.0, 8.0  # distance 10, bearing atan2(8, 6), zenith 90° in 3D
    aligned = body_frames(2, dim, "aligned", None)
    truth = [np.arctan2(8, 6)] + ([np.pi / 2] if dim == 3 else [])
    range_err, angle_err = [], []
    for tick in range(400):
        r = observe(x, aligned, params, rng.sensing(1, tick)).readings.reading(0)
        range_err.append(r.ranges[0] - 10.0)
        angle_err.append(r.bearings[0] - truth)
    range_err, angle_err = np.array(range_err), np.array(angle_err)
    assert np.abs(range_err).max() <= params.range_error
    assert np.abs(angle_err).max() <= params.angle_error
    # drawn afresh each tick and spread over the whole interval
    assert range_err.min() < -0.9 * params.range_error and range_err.max() > 0.9 * params.range_error
    assert angle_err.min() < -0.9 * params.angle_error and angle_err.max() > 0.9 * params.angle_error


def test_readings_are_shuffled():
    params = Params(range_error=0, angle_error_deg=0)
    x = np.array([[0.0, 0.0]] + [[float(k), 1.0] for k in range(1, 9)])
    aligned = body_frames(9, 2, "aligned", None)
    orders = {
        tuple(np.argsort(observe(x, aligned, params, rng.sensing(0, t)).readings.reading(0).ranges)) for t in range(20)
    }
    assert len(orders) > 10


def test_noise_is_per_tick_and_resumable():
    params = Params()
    x = np.random.default_rng(6).uniform(0, 30, (20, 2))
    f = body_frames(20, 2, "random", rng.stream(9, rng.FRAMES))
    a = observe(x, f, params, rng.sensing(9, 5))
    b = observe(x, f, params, rng.sensing(9, 5))
    c = observe(x, f, params, rng.sensing(9, 6))
    np.testing.assert_array_equal(a.readings.ranges, b.readings.ranges)
    assert not np.array_equal(a.readings.ranges, c.readings.ranges)


def test_body_frames_are_rotations():
    for dim in (2, 3):
        f = body_frames(50, dim, "random", np.random.default_rng(0))
        np.testing.assert_allclose(np.einsum("nij,nik->njk", f, f), np.broadcast_to(np.eye(dim), f.shape), atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(f), 1.0)
        v = np.random.default_rng(1).standard_normal((50, dim))
        np.testing.assert_allclose(to_world(f, to_body(f, v)), v, atol=1e-12)
