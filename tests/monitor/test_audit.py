"""The audit: each robot's first command of a tick against the bound its own reading allows."""

import numpy as np
import pytest
from traffic import info_of, traffic

from tether import law
from tether.monitor.live.audit import LAG, Audit
from tether.readings import Readings
from tether.scenario import resolve
from tether.wire import CommandsIn, ReadingsIn, decode_readings, keys

P = resolve("paper", bound="strict").params


def readings_in(ticks: list[int], ranges: list[float]) -> ReadingsIn:
    rows = Readings.concat([Readings.one([r], [[0.0]]) for r in ranges], 2)
    return ReadingsIn(list(range(len(ticks))), ticks, rows, {})


def commands_in(ticks: list[int], steps: list[tuple[float, float]], agent: str = "a") -> CommandsIn:
    return CommandsIn(
        list(range(len(ticks))), ticks, np.array(steps, dtype=float).reshape(-1, 2), [agent] * len(ticks), {}
    )


NONE = np.zeros(0, dtype=np.int64)


def test_a_tick_is_audited_whatever_the_order_of_its_messages():
    audit = Audit(P, 2, 2)
    audit.take_commands([0], commands_in([4], [(0.5, 0.0)]))  # bound (12.87 - 12) / 2 = 0.435
    audit.take_readings([1, 0], readings_in([4, 4], [12.0, 12.0]))
    audit.take_commands([0], commands_in([4], [(9.0, 0.0)]))  # a second command of robot 0: ignored
    assert audit.advance(5, NONE) == []  # the world took both commands; robot 1's has not come yet
    audit.take_commands([1], commands_in([4], [(0.4, 0.0)]))
    [settled] = audit.settle()  # now it has: the tick is settled at once
    assert settled.tick == 4 and settled.robots.tolist() == [0, 1]
    [violation] = settled.violations
    assert (violation.robot, violation.tick, violation.agent, violation.length) == (0, 4, "a", 0.5)
    assert settled.steps[0].tolist() == [0.5, 0.0] and settled.answered.tolist() == [True, True]
    assert (audit.audited, audit.violations, audit.unaudited) == (2, 1, 0)


def test_a_command_may_trail_the_world_s_state_by_many_ticks():
    audit = Audit(P, 2, 2)
    audit.take_readings([0, 1], readings_in([3, 3], [12.0, 12.0]))
    audit.take_commands([0], commands_in([3], [(0.1, 0.0)]))
    for tick in range(4, 4 + LAG - 1):
        assert audit.advance(tick, NONE) == []  # robot 1's command, which the world took, is on its way
    audit.take_commands([1], commands_in([3], [(0.1, 0.0)]))
    [settled] = audit.settle()
    assert settled.unaudited == 0 and audit.audited == 2


def test_what_is_never_paired_is_unaudited_never_a_violation():
    audit = Audit(P, 2, 2)
    audit.take_readings([0], readings_in([5], [12.0]))  # robot 0 held: no command
    audit.take_commands([1], commands_in([5], [(5.0, 0.0)]))  # robot 1: a command without its reading
    [settled] = audit.advance(6, np.array([0]))  # the world held robot 0: nothing more to wait for
    assert settled.violations == [] and settled.unaudited == 2
    audit.take_commands([0], commands_in([5], [(0.0, 0.0)]))  # after its tick was settled
    audit.take_readings([0], readings_in([7], [12.0]))
    audit.take_commands([1], commands_in([7], [(0.0, 0.0)]))
    assert audit.advance(8, NONE) == []  # robot 1's command came, robot 0's was lost ...
    [late] = audit.advance(7 + LAG, NONE)  # ... so the tick waits LAG ticks for it
    assert late.tick == 7 and late.unaudited == 2
    assert audit.close() == [] and (audit.audited, audit.violations, audit.unaudited) == (0, 0, 5)


@pytest.mark.parametrize("mode", ["strict", "corner", "corner-all", "safe"])
def test_every_verdict_is_the_law_s_on_that_reading_alone(mode):
    scenario = resolve("paper", bound=mode)
    rng = np.random.default_rng(7)
    readings = [(keys.parse(k).robot, p) for k, p in traffic(scenario, 6) if k.endswith("/reading")]
    audit, expected, steps = Audit(scenario.params, scenario.robots, 2), 0, []
    for robot, payload in readings:
        one = decode_readings([payload], 2)
        step = rng.normal(size=2) * rng.choice([0.01, 0.1, 0.5, 2.0])
        expected += not law.admissible(scenario.params, one.readings, step[None])[0]
        audit.take_readings([robot], one)
        audit.take_commands([robot], CommandsIn([0], one.ticks, step[None], ["a"], {}))
        steps.append(step)
    settled = audit.close()
    assert sum(len(s.violations) for s in settled) == audit.violations == expected > 0
    assert audit.audited == len(readings) and audit.unaudited == 0


def test_each_tick_s_readings_are_kept_in_robot_order():
    scenario = resolve("paper")
    payloads = [(keys.parse(k).robot, p) for k, p in traffic(scenario, 1) if k.endswith("/reading")]
    audit = Audit(scenario.params, scenario.robots, 2)
    order = np.random.default_rng(3).permutation(len(payloads))
    for chunk in np.array_split(order, 4):
        audit.take_readings([payloads[k][0] for k in chunk], decode_readings([payloads[k][1] for k in chunk], 2))
    [settled] = audit.close()
    whole = decode_readings([p for _, p in payloads], 2).readings
    assert settled.robots.tolist() == list(range(scenario.robots))
    np.testing.assert_array_equal(settled.readings.ranges, whole.ranges)
    np.testing.assert_array_equal(settled.readings.offsets, whole.offsets)
    assert info_of(scenario, 1).robots == len(settled.robots)


def test_a_law_other_than_tethers_own_is_measured_against_eq3_not_violated():
    audit = Audit(resolve("paper", bound="rng").params, 2, 2, own=False)
    audit.take_readings([0, 1], readings_in([4, 4], [12.0, 12.0]))
    audit.take_commands([0, 1], commands_in([4, 4], [(0.5, 0.0), (0.4, 0.0)]))  # eq. 3: 0.435
    [settled] = audit.advance(5, NONE)
    assert settled.violations == [] and settled.over_eq3 == 1
    assert audit.to_json() == {"audited": 2, "violations": 0, "unaudited": 0, "over_eq3": 1}
