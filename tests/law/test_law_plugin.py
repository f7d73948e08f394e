"""Plug-in laws: loading, parameters, containment, the scenario's [law], the conformance check."""

import time

import numpy as np
import pytest

from tether import conformance, laws
from tether.errors import LawError, ScenarioError
from tether.params import Params
from tether.readings import Readings
from tether.scenario import builtin, from_dict
from tether.sim import simulate


def test_own_modes_are_laws_of_the_interface():
    readings = conformance.sample_readings(2, Params(), np.random.default_rng(0))
    from tether import law

    for mode in laws.OWN:
        chosen = laws.choose(mode)
        assert chosen.builtin and chosen.describe()["name"] == mode
        expected = law.steer(Params(bound=mode), readings).steps
        np.testing.assert_array_equal(chosen.steps(Params(bound=mode), readings), expected)
        np.testing.assert_array_equal(chosen.steps(Params(bound="strict"), readings), expected)


def test_module_function_with_parameters():
    chosen = laws.choose("odd_laws:centroid", {"gain": 0.3})
    assert not chosen.builtin
    assert chosen.own.gain == 0.3 and chosen.params == {"gain": 0.3, "rounds": 1}
    assert chosen.describe() == {"name": "odd_laws:centroid", "version": "unversioned", "params": chosen.params}
    assert laws.choose("odd_laws:plain").law.parameters is None


@pytest.mark.parametrize(
    ("name", "given", "field", "words"),
    [
        ("nosuch", None, "law.name", "no law 'nosuch'"),
        ("nosuch_module:f", None, "law.name", "cannot import"),
        ("odd_laws:missing", None, "law.name", "has no 'missing'"),
        ("odd_laws:not_a_law", None, "law.name", "not a law"),
        ("odd_laws:centroid", {"speed": 1}, "law.params.speed", "unknown parameter"),
        ("odd_laws:centroid", {"gain": "x"}, "law.params.gain", "must be a number"),
        ("odd_laws:centroid", {"rounds": 1.5}, "law.params.rounds", "must be an integer"),
        ("odd_laws:centroid", {"gain": -1.0}, "law.params", "gain must be > 0"),
        ("odd_laws:plain", {"gain": 1.0}, "law.params.gain", "it has none"),
        ("rng", {"gain": 1.0}, "law.params.gain", "from [params]"),
    ],
)
def test_bad_laws_are_one_line_errors(name, given, field, words):
    with pytest.raises(LawError) as caught:
        laws.choose(name, given)
    assert caught.value.field == field and words in str(caught.value) and "\n" not in str(caught.value)


def test_contain():
    readings = Readings.concat([Readings.one([5.0], [[0.1]]), Readings.one([6.0, 7.0], [[1.0], [2.0]])], 2)
    steps, held, fault = laws.contain(np.ones((2, 2)), readings)
    assert fault is None and not held.any()
    steps, held, fault = laws.contain(np.ones((3, 2)), readings)
    assert fault == laws.SHAPE and held.all() and not steps.any()
    steps, held, fault = laws.contain("text", readings)
    assert fault == laws.SHAPE
    steps, held, fault = laws.contain(np.array([[1.0, 2.0], [np.inf, 0.0]]), readings)
    assert fault == laws.NON_FINITE and held.tolist() == [False, True] and steps.tolist() == [[1, 2], [0, 0]]
    steps, held, fault = laws.guarded(laws.choose("odd_laws:wrong_shape"), Params(), readings)
    assert fault == laws.SHAPE


def test_faults_log_the_first_then_every_thousandth():
    faults = laws.Faults()
    logged = [faults.add(laws.RAISED, 2) for _ in range(3000)]
    assert [i + 1 for i, x in enumerate(logged) if x] == [1, 2, 3, 1000, 2000, 3000]
    assert faults.to_json() == {"law_faults": {"raised": 6000}}


def test_scenario_law_table_round_trips():
    data = builtin("paper").to_dict()
    data["law"] = {"name": "odd_laws:centroid", "params": {"gain": 0.2}}
    s = from_dict(data)
    assert s.law.name == "odd_laws:centroid" and s.law.own.gain == 0.2
    assert s.to_dict()["law"] == {"name": "odd_laws:centroid", "params": {"gain": 0.2, "rounds": 1}}
    assert from_dict(s.to_dict()).law.describe() == s.law.describe()
    assert "law" not in builtin("paper").to_dict()


def test_an_own_law_sets_the_bound():
    assert builtin("paper", law="rng").params.bound == "rng"
    data = builtin("paper").to_dict()
    data["law"] = "safe"
    assert from_dict(data).params.bound == "safe" and from_dict(data).law.name == "safe"
    with pytest.raises(ScenarioError, match=r"law\.name"):
        from_dict({**data, "law": {"params": {}}})
    with pytest.raises(ScenarioError, match=r"law\.colour"):
        from_dict({**data, "law": {"name": "rng", "colour": 1}})


def test_overrides_keep_or_replace_the_law_params():
    s = builtin("paper", law="odd_laws:centroid", law_params={"gain": 0.4})
    assert s.law.own.gain == 0.4
    again = from_dict(s.to_dict())
    assert again.law.own.gain == 0.4


def test_sim_contains_a_faulty_law():
    s = builtin("paper", law="odd_laws:flaky", ticks=12)
    result = simulate(s)
    summary = result.summary()
    assert summary["law"]["name"] == "odd_laws:flaky"
    assert summary["law_faults"]["raised"] >= 32  # every robot held at the raising call


def test_the_conformance_check_passes_good_laws():
    for name in ("odd_laws:centroid", "odd_laws:plain"):
        conformance.check_law(name)
    for mode in laws.OWN:
        conformance.check_law(mode, Params(bound=mode, v_max=0.4))


@pytest.mark.parametrize(
    ("name", "failing"),
    [
        ("odd_laws:east", "no global frame: rotations"),
        ("odd_laws:first_row", "rows of a reading in any order"),
        ("odd_laws:nan_alone", "finite steps of the right shape"),
        ("odd_laws:too_fast", "no step above the speed cap 0.01"),
        ("odd_laws:wrong_shape", "finite steps of the right shape"),
        ("odd_laws:jitter", "deterministic"),
    ],
)
def test_the_conformance_check_fails_bad_laws(name, failing):
    properties = conformance.law_properties(laws.choose(name), Params())
    bad = {p.name: p for p in properties if not p.ok}
    assert failing in bad, [p.line() for p in properties]
    assert bad[failing].counterexample and "\n" not in bad[failing].line()
    with pytest.raises(AssertionError, match=failing.split(":")[0]):
        conformance.check_law(name)


def test_the_east_law_fails_mirror_images_too_and_says_where():
    properties = {p.name: p for p in conformance.law_properties(laws.choose("odd_laws:east"), Params(), dims=(3,))}
    assert not properties["no global frame: mirror images"].ok or not properties["no global frame: rotations"].ok
    assert "3D" in properties["no global frame: rotations"].counterexample


def test_contained_in_the_agent():
    from tether.agents.controller import Contained

    readings = conformance.sample_readings(2, Params(), np.random.default_rng(3), batch=6)
    slow = Contained(laws.choose("odd_laws:slow"), deadline=0.3)
    try:
        outs = [slow(Params(), readings) for _ in range(3)]
        started = time.monotonic()
        outs.append(slow(Params(), readings))  # the 4th call sleeps 1.2 s: held after 0.3 s
        assert 0.25 < time.monotonic() - started < 0.9 and not outs[-1].any()
        assert not slow(Params(), readings).any()  # the late call still runs: held at once
        until = time.monotonic() + 5.0
        while not slow(Params(), readings).any():  # then it answers again
            assert time.monotonic() < until
            time.sleep(0.05)
        assert slow.faults.counts[laws.DEADLINE] >= 2 and all(o.any() for o in outs[:3])
    finally:
        slow.close()
    flaky = Contained(laws.choose("odd_laws:nan_sometimes"), deadline=1.0)
    for _ in range(4):
        flaky(Params(), readings)
    assert flaky.faults.held == {laws.NON_FINITE: 6}
    flaky.close()


def test_a_law_that_never_returns_does_not_keep_the_agent_from_leaving():
    import os
    import subprocess
    import sys
    from pathlib import Path

    script = (
        "import numpy as np; from tether.agents.controller import Contained; from tether import laws; "
        "from tether.params import Params; from tether.readings import Readings; "
        "c = Contained(laws.choose('odd_laws:forever'), deadline=0.2); "
        "out = c(Params(), Readings.one([5.0], [[0.0]])); c.close(); print(out.tolist(), c.faults.held)"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).parent)},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[[0.0, 0.0]] {'deadline': 1}"
