"""A world resumed from a monitor's log (`tether world --resume`), below the bus: the state read
back from the log's last complete tick is the model's own state at that tick, bit for bit, and
the run continued from it with the log's live targets is the uninterrupted run. Bad logs are
refused with one line that names the problem."""

import numpy as np
import pytest
from runlog import Written, before, info_of, run, without_headings, write

from tether import law
from tether.model import observation, setup, transition
from tether.monitor.analysis.checkpoint import checkpoint
from tether.monitor.analysis.logfile import LogError
from tether.monitor.analysis.resume import disagreement, overridden, resumed_scenario
from tether.scenario import resolve

TICKS = 200
LEADER = resolve("paper").positions[-1]
LIVE = {20: LEADER + [2.0, 6.0], 60: LEADER + [-5.0, 5.0], 61: LEADER + [-10.0, 8.0]}


@pytest.fixture(scope="module")
def scenario():
    """The paper's group in an arena whose wall the leader meets at once (a reflected heading),
    with turns, one at the tick of a live target (the live target wins)."""
    x = LEADER
    arena = [[x[0] - 40, x[0] + 1.5], [x[1] - 1.0, x[1] + 40]]
    return resolve("paper", ticks=TICKS, arena=arena, turns=[[30, 120.0], [60, 0.0], [100, 270.0]], bound="safe")


@pytest.fixture(scope="module")
def whole(scenario):
    return run(scenario, TICKS, LIVE)


@pytest.fixture(scope="module")
def to_100(scenario, whole, tmp_path_factory):
    """A copy at the path given of the log, written once, of a monitor that recorded the run up
    to the state of tick 100 and closed its log (the world was gone)."""
    written = Written(tmp_path_factory.mktemp("logs"))
    return lambda path: written.copy(path, "to 100", info_of(scenario, TICKS), before(whole[0], 100))


def continued(scenario, start, seed):
    """The model's positions from `start` to the end, as a resumed world computes them."""
    world, state, out = setup(scenario, seed), start, [start.positions]
    while state.tick < TICKS:
        state = transition(world, state, law.steer(world.params, observation(world, state).readings).steps)
        out.append(state.positions)
    return np.stack(out)


def same_state(a, b) -> bool:
    arrays = [(a.positions, b.positions), (a.heading, b.heading), (a.target, b.target)]
    return a.tick == b.tick and all(
        (x is None and y is None) or (x is not None and y is not None and x.tobytes() == y.tobytes()) for x, y in arrays
    )


@pytest.mark.parametrize("tick", [5, 61, 150])
@pytest.mark.parametrize("headings", [True, False], ids=["heading-logged", "heading-recomputed"])
def test_the_resumed_state_is_the_model_s_own_and_the_run_goes_on_as_if_uninterrupted(
    tmp_path, scenario, whole, tick, headings
):
    messages, states = whole
    logged = before(messages if headings else without_headings(messages), tick + 1)  # killed before state tick+1
    path = tmp_path / "crashed.mcap"
    write(path, info_of(scenario, TICKS), logged, closed=False)
    ck = checkpoint(path)
    assert ck.cut_short and ck.tick == tick and ck.run == "unit" and ck.ticks == TICKS
    assert same_state(ck.state(), states[tick])
    assert ck.targets == [[t, p.tolist()] for t, p in LIVE.items() if t == tick + 1]
    known = {t: p for t, p in LIVE.items() if t <= tick + 1}  # the live targets the log can know of
    _, uninterrupted = run(scenario, TICKS, known) if known != LIVE else whole
    reference = np.stack([uninterrupted[t].positions for t in range(tick, TICKS + 1)])
    resumed = continued(resumed_scenario(ck), ck.state(), ck.seed)
    assert resumed.tobytes() == reference.tobytes()


def test_a_log_cut_short_resumes_from_its_last_whole_chunk(tmp_path, scenario, whole):
    messages, states = whole
    path = tmp_path / "run.mcap"
    write(path, info_of(scenario, TICKS), before(messages, 120))
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    ck = checkpoint(cut)
    assert ck.cut_short and 0 < ck.tick < 119 and same_state(ck.state(), states[ck.tick])


def test_a_resumed_run_s_own_log_resumes_again(tmp_path, scenario, whole):
    """A second crash: the resumed world's log carries the live targets it was given as scheduled
    ones, and resuming from it gives the same run again."""
    messages, states = whole
    first = tmp_path / "first.mcap"
    write(first, info_of(scenario, TICKS), before(messages, 61))
    ck = checkpoint(first)
    again = resumed_scenario(ck)
    assert [t for t, _ in again.targets] == [61] and ck.tick == 60
    later, _ = run(again, TICKS, start=ck.state(), seed=ck.seed)
    second = tmp_path / "second.mcap"
    write(second, info_of(again, TICKS, "w2", {"tick": 60, "log": first.name}), before(later, 150), closed=False)
    ck2 = checkpoint(second)
    assert ck2.tick == 149 and same_state(ck2.state(), states[149])
    assert continued(resumed_scenario(ck2), ck2.state(), ck2.seed)[-1].tobytes() == states[TICKS].positions.tobytes()


def test_bad_logs_are_refused_with_one_line_naming_the_problem(tmp_path, scenario, whole, to_100):
    messages, _ = whole
    data = to_100(tmp_path / "good.mcap").read_bytes()
    cases = {
        "corrupt": (data[: len(data) // 2] + bytes(3000) + data[len(data) // 2 + 3000 :], "is corrupt"),
        "head": (data[:40], "has no run metadata"),
        "text": (b"not a log at all", "is not an MCAP file"),
    }
    for name, (content, _) in cases.items():
        (tmp_path / f"{name}.mcap").write_bytes(content)
    nothing = tmp_path / "nothing.mcap"
    write(nothing, info_of(scenario, TICKS), [m for m in messages[:1]])
    finished = tmp_path / "finished.mcap"
    write(finished, info_of(scenario, TICKS), messages)
    expected = {
        **{n: said for n, (_, said) in cases.items()},
        "nothing": "holds no world state",
        "finished": "finished",
    }
    expected["missing"] = "no such file"
    for name, said in expected.items():
        with pytest.raises(LogError, match=said) as caught:
            checkpoint(tmp_path / f"{name}.mcap")
        assert "\n" not in str(caught.value)


def test_a_scenario_given_again_must_be_the_log_s(tmp_path, to_100):
    ck = checkpoint(to_100(tmp_path / "run.mcap"))
    logged = resumed_scenario(ck)
    assert disagreement(overridden(ck), logged, ticks=False) is None
    assert disagreement(overridden(ck, ticks=TICKS), logged, ticks=True) is None
    assert "field 'params.bound' is 'strict' here, 'safe' in the log" in disagreement(
        overridden(ck, bound="strict"), logged, ticks=False
    )
    assert "field 'ticks'" in disagreement(overridden(ck, ticks=50), logged, ticks=True)
    assert "it is scenario 'deadlock', the log's is 'paper'" in disagreement(resolve("deadlock"), logged, ticks=False)
    other = overridden(ck, targets=[[61, (LEADER + 1).tolist()]])
    assert "target at tick 61" in disagreement(other, logged, ticks=False)


@pytest.mark.parametrize("tick", [10, 45, 100])
def test_a_run_resumed_across_joins_and_leaves_goes_on_as_if_uninterrupted(tmp_path, tick):
    """examples/scenarios/open-group.toml (§VII): a log cut before the state of tick + 1 resumes at
    tick with the group of that tick (newcomers' rows, who left) and its joins and leaves applied;
    the continued run, with the scenario's later joins and leaves, is the uninterrupted one."""
    from pathlib import Path

    scenario = resolve(str(Path(__file__).resolve().parents[2] / "examples" / "scenarios" / "open-group.toml"))
    ticks = scenario.ticks
    messages, states = run(scenario, ticks)
    path = tmp_path / "crashed.mcap"
    write(path, info_of(scenario, ticks), before(messages, tick + 1), closed=False)
    ck = checkpoint(path)
    start = ck.state()
    assert same_state(start, states[tick])
    assert (start.present is None) == (states[tick].present is None)
    assert start.present is None or start.present.tobytes() == states[tick].present.tobytes()
    _, again = run(resumed_scenario(ck), ticks, start=start)
    for t in range(tick, ticks + 1):
        assert same_state(again[t], states[t]), t
    assert len(again[ticks].positions) == 11 and not again[ticks].present[7]


@pytest.mark.parametrize("tick", [30, 31, 55])
def test_live_joins_and_leaves_before_the_resumed_tick_are_in_its_state_and_none_after_is_taken_up(tmp_path, tick):
    """Joins and leaves that came live (`tether robots`, a viewer) rather than from the scenario:
    one decided at or before the last logged state is in that state (the newcomer's row, who
    left) and the resumed run goes on as the uninterrupted one; one the log's world decided after
    its last state (a crash between the decision and the state) is not taken up again
    (docs/protocol.md): the resumed run is the one without it."""
    from pathlib import Path

    scenario = resolve(str(Path(__file__).resolve().parents[2] / "examples" / "scenarios" / "open-group.toml"))
    ticks = scenario.ticks
    probe = run(scenario, ticks)[1]
    near = probe[30].positions[8] + [1.5, 0.5]  # 1.6 from the newcomer 8: in range
    requests = {30: ([near], []), 55: ([], [1])}
    messages, states = run(scenario, ticks, requests=requests)
    assert len(states[30].positions) == 11 and not states[55].present[1]  # the live newcomer is robot 10
    path = tmp_path / "crashed.mcap"
    write(path, info_of(scenario, ticks), before(messages, tick + 1), closed=False)
    ck = checkpoint(path)
    start = ck.state()
    assert same_state(start, states[tick])
    later = {t: r for t, r in requests.items() if t > tick}  # (asked again of the resumed world)
    _, again = run(resumed_scenario(ck), ticks, start=start, requests=later)
    for t in range(tick, ticks + 1):
        assert same_state(again[t], states[t]), t
    # killed after deciding the live join of tick 30 but before publishing the state of 30
    write(path, info_of(scenario, ticks), before(messages, 30), closed=False)
    ck = checkpoint(path)
    assert ck.tick == 29 and len(ck.positions) == 10  # (the two newcomers of tick 10, not the live one)
    _, again = run(resumed_scenario(ck), ticks, start=ck.state())
    for t in range(29, ticks + 1):
        assert same_state(again[t], probe[t]), t
