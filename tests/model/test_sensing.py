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


def reference_observe(positions, frames, params, rng, pairs=None, noise="uniform"):
    """observe() as it was before its numba kernels (numpy throughout): the reference it must
    equal to the last bit."""
    from tether.model.sensing import errors

    robots, dim = positions.shape
    if pairs is None:
        pairs = geometry.links(positions, params.d_max)
    src = np.concatenate([pairs[:, 0], pairs[:, 1]])
    dst = np.concatenate([pairs[:, 1], pairs[:, 0]])
    canonical = np.argsort(src * robots + dst, kind="stable")
    src, dst = src[canonical], dst[canonical]
    rel = to_body(frames.take(src, axis=0), positions.take(dst, axis=0) - positions.take(src, axis=0))
    true_range = rel[:, 0] * rel[:, 0]
    for i in range(1, dim):
        true_range += rel[:, i] * rel[:, i]
    true_range = np.sqrt(true_range)
    ranges = np.maximum(0.0, true_range + errors(rng, params.range_error, len(src), noise))
    if dim == 2:
        angles = np.arctan2(rel[:, 1], rel[:, 0])[:, None]
    else:
        zenith = np.arccos(np.clip(rel[:, 2] / np.maximum(true_range, 1e-300), -1.0, 1.0))
        angles = np.stack([np.arctan2(rel[:, 1], rel[:, 0]), zenith], axis=1)
    angles = angles + errors(rng, params.angle_error, angles.shape, noise)
    shuffled = np.argsort(src + rng.random(len(src)), kind="stable")
    offsets = np.zeros(robots + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=robots), out=offsets[1:])
    return offsets, ranges[shuffled], angles[shuffled]


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("noise", ["uniform", "extreme", "none"])
def test_observe_is_the_numpy_reference_bit_for_bit(dim, noise):
    params = Params()
    generator = np.random.default_rng(dim)
    for robots in (0, 1, 2, 5, 32, 150, 700):
        x = generator.uniform(0, 4 * np.sqrt(robots) + 1, (robots, dim))
        if robots > 3:
            x[3] = x[2] + np.eye(dim)[0] * params.d_max  # a link at exactly d_max
        f = body_frames(robots, dim, "random", generator)
        for tick in range(3):
            got = observe(x, f, params, rng.sensing(4, tick), noise=noise).readings
            offsets, ranges, bearings = reference_observe(x, f, params, rng.sensing(4, tick), noise=noise)
            np.testing.assert_array_equal(got.offsets, offsets)
            assert got.ranges.tobytes() == ranges.tobytes()
            assert got.bearings.tobytes() == bearings.tobytes()


def test_observe_takes_the_links_in_any_order():
    params = Params()
    x = np.random.default_rng(5).uniform(0, 40, (60, 2))
    f = body_frames(60, 2, "random", np.random.default_rng(6))
    pairs = geometry.links(x, params.d_max)
    jumbled = pairs[np.random.default_rng(7).permutation(len(pairs))][:, ::-1]
    a = observe(x, f, params, rng.sensing(1, 1)).readings
    b = observe(x, f, params, rng.sensing(1, 1), pairs=jumbled).readings
    assert a.ranges.tobytes() == b.ranges.tobytes() and a.bearings.tobytes() == b.bearings.tobytes()
    with pytest.raises(ValueError):
        observe(x, f, params, rng.sensing(1, 1), pairs=np.array([[0, 60]]))


def test_a_crowd_shuffles_as_the_reference():
    """Over 32 rows a robot's rows take the kernel's merge sort instead of its insertion sort."""
    params = Params()
    x = np.random.default_rng(8).uniform(0, 8, (80, 3))
    f = body_frames(80, 3, "random", np.random.default_rng(9))
    got = observe(x, f, params, rng.sensing(2, 0)).readings
    offsets, ranges, bearings = reference_observe(x, f, params, rng.sensing(2, 0))
    assert np.diff(offsets).min() > 32
    assert got.ranges.tobytes() == ranges.tobytes() and got.bearings.tobytes() == bearings.tobytes()


def test_streams_are_numpy_s_bit_for_bit():
    """rng.stream computes SeedSequence's hash itself: the same Generator state as numpy's, for
    one-word and many-word seeds and keys; spawning and other seed types are numpy's own."""
    generator = np.random.default_rng(0)
    cases = [(0, 0, 0), (0, 1), (5, 0, 7), (2**32 - 1, 2, 2**32 - 1), (2**32, 0, 2**32), (2**70 + 3, 0, 12)]
    cases += [(1, 2, 3, 4, 5), (np.int64(4), 0, 9), (3,)]
    cases += [(int(generator.integers(0, 2**63)), int(generator.integers(0, 3)), int(t)) for t in range(500)]
    for seed, *key in cases:
        expected = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))
        got = rng.stream(seed, *key)
        assert got.bit_generator.state == expected.bit_generator.state, (seed, key)
        np.testing.assert_array_equal(got.random(3), expected.random(3))
    children = rng.sensing(3, 4).spawn(2)
    expected = np.random.default_rng(np.random.SeedSequence(3, spawn_key=(rng.SENSING, 4))).spawn(2)
    assert [c.bit_generator.state for c in children] == [e.bit_generator.state for e in expected]
    with pytest.raises(ValueError):
        rng.stream(-1, 0)


def test_the_compiled_pcg64_draws_numpy_s_doubles_bit_for_bit():
    """rng.pcg64 and rng.doubles (the fused tick's draws) against numpy's PCG64 Generator: its
    state after seeding, then uniform(a, b) and random() draws in turn, for one-word and many-word
    seeds and keys, and bounds of zero."""
    generator = np.random.default_rng(1)
    cases = [(0, (0, 0)), (5, (0, 7)), (2**32 - 1, (0, 2**32 - 1)), (2**70 + 3, (0, 12)), (1, (2, 3, 4))]
    cases += [(int(generator.integers(0, 2**63)), (0, int(t))) for t in range(200)]
    for seed, key in cases:
        expected = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))
        pcg = rng.pcg64(rng.entropy(seed, key))
        state = expected.bit_generator.state["state"]
        assert (int(pcg[0]) << 64 | int(pcg[1]), int(pcg[2]) << 64 | int(pcg[3])) == (state["state"], state["inc"])
        for bound, shape in ((0.3, 37), (0.05, (37, 1)), (0.0, 5), (None, 41)):
            want = expected.random(shape) if bound is None else expected.uniform(-bound, bound, shape)
            got = np.empty(shape)
            low, high = (0.0, 1.0) if bound is None else (-bound, bound)
            rng.doubles(pcg, got, low, high - low)
            assert got.tobytes() == want.tobytes(), (seed, key, bound)
