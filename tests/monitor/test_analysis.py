"""Reading a log back: `tether inspect`'s summary, and its verdict on logs cut short or corrupt."""

import shutil
from dataclasses import replace

import pytest
from test_log import record
from traffic import info_of

from tether.monitor.analysis import inspect
from tether.monitor.analysis.logfile import MAGIC, LogError, open_log
from tether.monitor.live.handler import Recording
from tether.scenario import resolve

TICKS = 30


@pytest.fixture(scope="module")
def strict():
    return resolve("paper", bound="strict")


@pytest.fixture(scope="module")
def logged(tmp_path_factory, strict):
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    monitor, recorder, _ = record(path, strict, TICKS, scale={7: 3.0})
    recorder.metadata("summary", monitor.summary(str(path)))
    recorder.close()
    return path, monitor.summary(str(path))


def test_inspect_reads_back_what_the_monitor_counted(logged):
    path, expected = logged
    summary, series = inspect.read(path)
    assert not summary["cut_short"] and summary["indexed"] and summary["phase"] == "done"
    assert summary["ticks"] == TICKS and summary["states"] == TICKS + 1 and summary["first_tick"] == 0
    assert summary["links_first"] == expected["links_initial"] and summary["links_last"] == expected["links_final"]
    assert summary["link_breaks"] == expected["link_breaks"]
    assert summary["violations"] == expected["violations"] > 0 and set(summary["violators"]) == {"r007"}
    assert summary["leader_path"] == pytest.approx(expected["leader_path"], abs=1e-3)
    assert summary["channels"]["/robots/readings"]["messages"] == TICKS
    assert len(series.frames) == TICKS + 1 and len(series.leader_path) == TICKS + 1
    assert "violations" in inspect.text(summary)


def test_inspect_names_the_law_and_counts_its_steps_over_eq3_when_it_is_not_tethers_own(tmp_path, strict):
    law = {"name": "mine:steer", "version": "0.1", "params": {"gain": 2.0}}
    path = tmp_path / "mine.mcap"
    monitor, recorder, _ = record(path, strict, TICKS, info=replace(info_of(strict, TICKS), law=law), scale={7: 3.0})
    recorder.metadata("summary", monitor.summary(str(path)))
    recorder.close()
    summary, _ = inspect.read(path)
    assert summary["law"] == "mine:steer 0.1 (gain=2.0)"
    assert summary["violations"] == 0 and summary["over_eq3"] == monitor.summary(str(path))["over_eq3"] > 0
    assert "over eq. 3" in inspect.text(summary) and "mine:steer 0.1" in inspect.text(summary)


def test_a_log_of_tethers_own_law_names_its_mode_and_has_no_over_eq3(logged):
    summary, _ = inspect.read(logged[0])
    assert summary["law"] == "strict" and "over_eq3" not in summary  # (a log naming no law: its bound mode)


def test_a_log_cut_short_reads_back_up_to_its_last_flushed_chunk(tmp_path, strict):
    path = tmp_path / "cut.mcap"
    _, recorder, _ = record(path, strict, 12)
    recorder.flush()  # flushed, never closed: no summary, no footer, as after a SIGKILL
    flushed = path.stat().st_size
    for size in (flushed, flushed - 7):
        cut = tmp_path / f"cut{size}.mcap"
        shutil.copyfile(path, cut)
        with open(cut, "r+b") as f:
            f.truncate(size)
        assert open_log(cut).cut_short
        summary, _ = inspect.read(cut)
        assert summary["cut_short"] and not summary["indexed"] and summary["robots"] == 32  # metadata came first
        if size == flushed:
            assert summary["ticks"] == 12 and summary["states"] == 13
        assert "CUT SHORT" in inspect.text(summary)
    recorder.close()


def test_a_corrupt_log_is_refused_not_summarised(logged, tmp_path):
    path, _ = logged
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 5000] = bytes(5000)  # 5 kB overwritten in the middle
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(LogError, match="corrupt"):
        inspect.read(bad)


@pytest.mark.parametrize("content", [b"", MAGIC[:4], b"not an mcap file at all" * 5, bytes(100)])
def test_what_is_not_an_mcap_log_says_so(tmp_path, content):
    bad = tmp_path / "x.mcap"
    bad.write_bytes(content)
    with pytest.raises(LogError, match="not an MCAP"):
        inspect.read(bad)


def test_a_log_of_nothing_but_its_magic_is_cut_short_with_no_state(tmp_path):
    bare = tmp_path / "bare.mcap"
    bare.write_bytes(MAGIC)
    summary, _ = inspect.read(bare)
    assert summary["cut_short"] and summary["states"] == 0 and summary["ticks"] is None


def test_an_empty_recording_options_log_still_reads(tmp_path, strict):
    path = tmp_path / "lean.mcap"
    _, recorder, _ = record(path, strict, 5, Recording(mirror=False, every=5))
    recorder.close()
    summary, _ = inspect.read(path)
    assert "/robots/readings" not in summary["channels"] and summary["states"] == 6
