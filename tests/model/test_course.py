"""The leader's course: scheduled turns, mirror reflection off each wall, unit headings."""

from __future__ import annotations

import numpy as np
import pytest

from tether.model.course import Course, check_target, next_heading, path, reflect, scheduled
from tether.scenario import builtin

BOX2 = np.array([[0.0, 10.0], [0.0, 10.0]])
BOX3 = np.array([[0.0, 10.0], [0.0, 10.0], [0.0, 10.0]])


def unit(*v):
    v = np.array(v, dtype=float)
    return v / np.linalg.norm(v)


def test_turns_apply_at_their_tick_only():
    course = Course(unit(1, 0), ((3, unit(0, 1)), (7, unit(-1, 0))), None, 0.3)
    assert scheduled(course, 2) is None and scheduled(course, 3) == pytest.approx([0, 1])
    h = course.heading
    seen = []
    for tick in range(10):
        h, _ = next_heading(course, tick, [0.0, 0.0], h)
        seen.append(h.tolist())
    assert seen[:3] == [[1, 0]] * 3
    assert seen[3:7] == [[0, 1]] * 4
    assert seen[7:] == [[-1, 0]] * 3


def test_turn_at_tick_zero_replaces_initial_heading():
    course = Course(unit(1, 0), ((0, unit(0, -1)),), None, 1.0)
    assert next_heading(course, 0, [0, 0], course.heading)[0] == pytest.approx([0, -1])


@pytest.mark.parametrize("axis,side", [(0, 0), (0, 1), (1, 0), (1, 1)])
def test_reflects_off_each_wall_2d(axis, side):
    position = np.array([5.0, 5.0])
    position[axis] = 9.9 if side else 0.1
    outward = np.array([0.6, 0.8]) if axis == 1 else np.array([0.8, 0.6])
    outward[axis] = abs(outward[axis]) * (1 if side else -1)
    course = Course(outward, (), BOX2, 0.3)
    h, _ = next_heading(course, 1, position, outward)
    expected = outward.copy()
    expected[axis] = -expected[axis]
    assert h == pytest.approx(expected) and np.linalg.norm(h) == pytest.approx(1.0)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("side", [0, 1])
def test_reflects_off_each_wall_3d(axis, side):
    position = np.full(3, 5.0)
    position[axis] = 10.05 if side else -0.05  # already outside
    h = unit(1, 1, 1)
    h[axis] = abs(h[axis]) * (1 if side else -1)
    out, _ = next_heading(Course(h, (), BOX3, 0.3), 0, position, h)
    assert out[axis] == pytest.approx(-h[axis])
    assert np.delete(out, axis) == pytest.approx(np.delete(h, axis))


def test_no_reflection_when_step_stays_inside_or_points_inward():
    h = unit(-1, 0)
    assert reflect(BOX2, [0.5, 5], h, 0.3) == pytest.approx(h)  # 0.5 - 0.3 stays inside
    assert reflect(BOX2, [-1.0, 5], unit(1, 0), 0.3) == pytest.approx([1, 0])  # outside but heading in
    assert reflect(BOX2, [0.2, 5], h, 0.3) == pytest.approx([1, 0])  # would cross x = 0


def test_corner_reflects_both_components():
    h = unit(1, 1)
    assert next_heading(Course(h, (), BOX2, 0.5), 0, [9.9, 9.9], h)[0] == pytest.approx(unit(-1, -1))


def test_turn_towards_a_wall_is_reflected_the_same_tick():
    course = Course(unit(1, 0), ((4, unit(-1, 0)),), BOX2, 0.3)
    assert next_heading(course, 4, [0.1, 5], unit(1, 0))[0] == pytest.approx([1, 0])


def test_free_path_stays_in_arena_and_unit_length():
    course = Course(unit(1, 0.37), ((50, unit(-0.2, 1)), (120, unit(1, -1))), BOX2, 0.3)
    positions, headings = path(course, [5.0, 5.0], 400)
    assert np.allclose(np.linalg.norm(headings, axis=1), 1.0, atol=1e-12)
    assert (positions >= BOX2[:, 0] - 1e-9).all() and (positions <= BOX2[:, 1] + 1e-9).all()


def test_from_scenario_and_paper_course_bounces():
    s = builtin("paper")
    course = Course.from_scenario(s)
    assert course.speed == s.params.leader_speed and course.turns[0][0] == s.turns[0][0]
    positions, headings = path(course, s.positions[s.leader], s.ticks)
    assert (positions >= s.arena[:, 0] - 1e-9).all() and (positions <= s.arena[:, 1] + 1e-9).all()
    turn_ticks = {t for t, _ in s.turns}
    bounces = [t for t in range(1, s.ticks) if t not in turn_ticks and not np.array_equal(headings[t], headings[t - 1])]
    assert len(bounces) >= 3
    assert np.allclose(np.linalg.norm(headings, axis=1), 1.0, atol=1e-12)


def test_paper_3d_course_is_three_dimensional():
    s = builtin("paper-3d")
    positions, headings = path(Course.from_scenario(s), s.positions[s.leader], 2000)
    assert headings.shape == (2000, 3) and np.allclose(np.linalg.norm(headings, axis=1), 1.0)
    assert (positions >= s.arena[:, 0] - 1e-9).all() and (positions <= s.arena[:, 1] + 1e-9).all()


def test_bad_course_is_rejected():
    with pytest.raises(ValueError):
        Course(unit(1, 0), ((5, unit(0, 1)), (5, unit(1, 0))))
    with pytest.raises(ValueError):
        Course([0.0, 0.0])
    with pytest.raises(ValueError):
        Course(unit(1, 0), (), np.array([[1.0, 0.0], [0.0, 1.0]]))


def test_a_target_is_headed_for_and_held_once_reached():
    course = Course([1.0, 0.0], (), None, 0.5, target=[10.0, 0.0], reach=1.0)
    h, target = next_heading(course, 0, [0.0, 0.0], course.heading, course.target)
    assert h == pytest.approx([1, 0]) and list(target) == [10.0, 0.0]
    h, _ = next_heading(course, 1, [0.0, 5.0], h, target)
    assert h == pytest.approx(np.array([10.0, -5.0]) / np.hypot(10, 5))
    h, _ = next_heading(course, 2, [9.5, 0.0], h, target)
    assert list(h) == [0.0, 0.0]  # within reach: the leader holds still
    positions, _ = path(course, [0.0, 0.0], 40)
    assert np.linalg.norm(positions[-1] - [10.0, 0.0]) <= 1.0 and positions[-1][0] == positions[-2][0]


def test_the_most_recent_instruction_wins():
    turn, later = unit(0, 1), [0.0, -20.0]
    course = Course([1.0, 0.0], ((5, turn), (9, unit(-1, 0))), None, 0.3, target=[50.0, 0.0], targets=((9, later),))
    _, target = next_heading(course, 4, [0, 0], course.heading, course.target)
    assert list(target) == [50.0, 0.0]  # the scenario's target
    h, target = next_heading(course, 5, [0, 0], course.heading, target)
    assert target is None and h == pytest.approx(turn)  # a turn drops the target
    h, target = next_heading(course, 9, [0, 0], h, target)
    assert list(target) == later and h == pytest.approx([0, -1])  # a target wins a tie with a turn


@pytest.mark.parametrize(
    "target, problem",
    [
        ([1.0, 2.0, 3.0], "is 2 numbers"),
        ([np.nan, 0.0], "finite"),
        ([500.0, 0.0], "outside the arena"),
        ("x", "2 numbers"),
    ],
)
def test_a_bad_target_is_refused_with_a_clear_reason(target, problem):
    with pytest.raises(ValueError, match=problem):
        check_target(target, 2, np.array([[-10.0, 10.0], [-10.0, 10.0]]))
