"""A recording's report by its own system (arm_analysis.system_report.analyze), on the known flex2-like bag
(known_bags): the system found from the recording or named, the window, the report written where asked."""
import json
import re

import pytest

pytest.importorskip("mcap")

from arm_analysis import analyze, report_writer  # noqa: E402
from arm_analysis.recording import NotAnalysable  # noqa: E402
from arm_recording.bag_writer import BagWriter  # noqa: E402
from arm_recording.qos_profiles import qos_profiles_yaml  # noqa: E402
from known_bags import N, RUN_INFO, write_bag  # noqa: E402


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return write_bag(tmp_path_factory.mktemp("report") / "run")


def test_the_recordings_system_reports_it_into_the_folder_given(bag, tmp_path):
    import arm_flex2.report
    report, module = analyze(bag, plots=False, out=tmp_path / "a")
    assert module is arm_flex2.report
    assert report["steps"] == N - 1 and report["window"] == RUN_INFO["window"]
    assert report_writer.dumps(report_writer.read(tmp_path / "a")) == report_writer.dumps(report)
    assert json.loads((tmp_path / "a" / "report.json").read_text())["steps"] == N - 1
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["report.json", "report.md"]
    assert (tmp_path / "a" / "report.md").read_text() == module.markdown(report)


def test_the_window_asked_for_is_the_reports(bag, tmp_path):
    report, _ = analyze(bag, window=(0.015, 0.025), plots=False, out=tmp_path / "w")
    assert report["window"] == [0.015, 0.025]


def test_a_system_named_is_used_whatever_the_recording_says(bag, tmp_path):
    from arm_common.system import UnknownSystem
    with pytest.raises(NotAnalysable, match="link1"):   # flex1's report reads its one link: this bag is flex2's
        analyze(bag, plots=False, system_name="flex1", out=tmp_path / "f")
    with pytest.raises(UnknownSystem, match="unknown system 'no_such_system'"):
        analyze(bag, plots=False, system_name="no_such_system", out=tmp_path / "x")


def test_by_default_the_figures_are_written_beside_the_report(bag, tmp_path):
    report, _ = analyze(bag, out=tmp_path / "p")
    assert {"report.json", "report.md"} < {p.name for p in (tmp_path / "p").iterdir()}
    assert any(p.suffix == ".png" for p in (tmp_path / "p").iterdir())


def test_a_run_that_ended_before_its_first_step_is_not_analysable(tmp_path):
    with BagWriter(tmp_path / "early") as writer:
        writer.add_topic("/clock", "rosgraph_msgs/msg/Clock", qos_profiles_yaml())
    with pytest.raises(NotAnalysable, match=f"^{re.escape(str(tmp_path / 'early'))}: no step was recorded "
                                            r"\(no /joint_states in the recording\)$") as err:
        analyze(tmp_path / "early", plots=False)
    assert err.value.exit_code == 2


@pytest.fixture(scope="module")
def just_long(tmp_path_factory):
    """A flex2-like run of 30.6 s of simulated time: just longer than a stretch."""
    from known_bags import write_long_flex2_bag
    return write_long_flex2_bag(tmp_path_factory.mktemp("long") / "run", n=154)[0]


def handed(monkeypatch, module):
    """What `analyze` hands the report module's analyse_recording: a path, or a Recording read whole."""
    got = []
    monkeypatch.setattr(module, "analyse_recording", lambda rec, window, plots, out: got.append(rec) or {})
    return got


def test_a_recording_longer_than_a_stretch_goes_by_its_path_to_a_report_that_streams(just_long, bag, monkeypatch):
    import arm_flex2.report
    from arm_analysis.recording import Recording
    got = handed(monkeypatch, arm_flex2.report)
    analyze(just_long, plots=False)
    analyze(bag, plots=False)
    assert got[0] == just_long and isinstance(got[1], Recording) and got[1].joint_states.t.max() < 1.0


def test_to_a_report_that_does_not_stream_a_long_recording_is_loaded_whole(just_long, monkeypatch):
    import arm_flex2.report
    from arm_analysis.recording import Recording
    monkeypatch.delattr(arm_flex2.report, "STREAMS")
    got = handed(monkeypatch, arm_flex2.report)
    analyze(just_long, plots=False)
    assert isinstance(got[0], Recording) and got[0].joint_states.t.max() == pytest.approx(30.6)
