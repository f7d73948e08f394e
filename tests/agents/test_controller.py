"""The agent's handler: readings in, commands out, each robot steered from its own reading alone."""

import msgpack
import numpy as np

from tether import law
from tether.agents.controller import Controller
from tether.model import initial, observation, setup
from tether.scenario import resolve
from tether.wire import Rejection, decode_commands, decode_readings, encode_readings, keys


def tick_payloads(name="paper", tick=0):
    scenario = resolve(name)
    world = setup(scenario)
    readings = observation(world, initial(scenario, world)).readings
    return scenario, encode_readings(tick, readings)


def controller_of(scenario, robots=None, **kwargs):
    c = Controller(scenario.params, "a1", scenario.dim, **kwargs)
    for i in robots if robots is not None else range(scenario.robots):
        c.add(keys.rid(i, scenario.robots))
    return c


def test_each_command_is_the_law_on_its_own_reading_alone():
    for name in ("paper", "paper-3d"):
        scenario, payloads = tick_payloads(name, tick=5)
        items = [(keys.rid(i, scenario.robots), p) for i, p in enumerate(payloads)]
        rng = np.random.default_rng(1)
        order = rng.permutation(len(items))
        results = controller_of(scenario).handle([items[k] for k in order])
        for k, result in zip(order, results):
            alone = decode_readings([payloads[k]], scenario.dim).readings
            expected = law.steer(scenario.params, alone).steps[0]
            command = decode_commands([result], scenario.dim)
            assert command.ticks == [5] and command.agents == ["a1"]
            assert command.steps[0].tobytes() == expected.tobytes()


def test_bad_readings_are_rejected_by_reason_and_the_rest_steered():
    scenario, payloads = tick_payloads()
    c = controller_of(scenario, robots=[0, 1, 2])
    rid = [keys.rid(i, scenario.robots) for i in range(4)]
    nan = msgpack.packb(
        {
            "v": 1,
            "kind": "reading",
            "tick": 0,
            "dim": 2,
            "ranges": np.array([np.nan]).tobytes(),
            "bearings": np.zeros(1).tobytes(),
        }
    )
    results = c.handle(
        [(rid[0], payloads[0]), (rid[3], payloads[3]), (rid[1], nan), (rid[2], payloads[2]), (rid[2], payloads[2])]
    )
    kinds = [r.reason if isinstance(r, Exception) else "command" for r in results]
    assert kinds == ["command", Rejection.UNKNOWN_ROBOT, Rejection.NON_FINITE, "command", Rejection.WRONG_TICK]
    again = c.handle([(rid[0], payloads[0])])  # tick 0 again: not after the last tick robot 0 answered
    assert again[0].reason == Rejection.WRONG_TICK


def test_the_law_is_the_controller_s_to_replace():
    scenario, payloads = tick_payloads()

    def twice(params, readings):
        return 2.0 * law.steer(params, readings).steps

    plain, doubled = controller_of(scenario, [0]), controller_of(scenario, [0], steer=twice)
    item = [(keys.rid(0, scenario.robots), payloads[0])]
    step = decode_commands(plain.handle(item), 2).steps[0]
    np.testing.assert_array_equal(decode_commands(doubled.handle(item), 2).steps[0], 2.0 * step)


def test_after_a_gap_only_a_restart_takes_the_world_s_tick_again():
    """A world that went and came back (a healed partition) goes on from its own tick: the gap is
    refused until the agent restarts its controllers, then steered, and a repeat is refused again."""
    scenario, first = tick_payloads(tick=10)
    _, later = tick_payloads(tick=60)
    c = controller_of(scenario, robots=[0])
    rid = keys.rid(0, scenario.robots)
    assert isinstance(c.handle([(rid, first[0])])[0], bytes)
    assert c.handle([(rid, later[0])])[0].reason == Rejection.WRONG_TICK
    c.restart()
    assert decode_commands(c.handle([(rid, later[0])]), 2).ticks == [60]
    assert c.handle([(rid, later[0])])[0].reason == Rejection.WRONG_TICK
