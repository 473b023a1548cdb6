"""The report of an arm from a URDF (arm_urdf.report) reads a recording as the stack writes it: the twin of a run
written to an MCAP bag here gives, read back, each link's errors and each motor's currents of the twin's own
arrays; its markdown says each figure."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("mcap")
pytest.importorskip("rosbags.typesys")

from arm_analysis import report_writer  # noqa: E402
from arm_analysis.recording import NotAnalysable  # noqa: E402
from arm_recording.bag_writer import BagWriter, qos_profiles_yaml  # noqa: E402
from arm_urdf import analysis, report  # noqa: E402
from urdf_runs import SETTINGS, FakeRecording, synthetic, write_twin_bag  # noqa: E402


def test_the_markdown_of_a_report():
    rep = analysis.analyse(synthetic(FakeRecording(design={"law": "lqr", "motor_links": {"m2": "l2"}},
                                                 sim={"wall_s": "0.25", "steps_per_s": "16"})))
    assert report.markdown(rep).splitlines() == [
        "# urdf-hold: lqr on my.urdf", "",
        "Ts = 0.1 s, duration 0.4 s, window [0, 0.4] s", "",
        "| link | largest error e = q − q̃ | RMS error | final error |", "|---|---|---|---|",
        "| l1 | -1.0000e-01 | 5.590e-02 | 0.000e+00 |",
        "| l2 | 2.0000e-01 | 1.095e-01 | 0.000e+00 |", "",
        "| motor | peak current [A] | RMS current [A] | at the limit [s] |", "|---|---|---|---|",
        "| m1 | 4 | 2.739 | 0.000 |", "| m2 | 2 | 1.173 | 0.000 |", "",
        "Largest spring twist θ − q: m2 3.000e-01 (rad or m).", "",
        "Run: 4 steps, 0.25 s wall (16 steps/s); rejected 0, saturated 0, stale 0, retransmits 0; sim: sim ended"]


def test_the_markdown_of_a_truncated_run_without_springs_or_numbers():
    rep = analysis.analyse(synthetic())
    rep.update(truncated=True, truncation_reason="disk full", spring_twist={}, settings={})
    rep["errors"]["l1"]["rms"] = math.nan
    rep["currents"]["m1"]["peak_abs"] = None
    lines = report.markdown(rep).splitlines()
    assert lines[2] == "Ts = 0.001 s, duration None s, window [0, 0.4] s"
    assert lines[6] == "| l1 | -1.0000e-01 | – | 0.000e+00 |" and lines[11] == "| m1 | – | 2.739 | 0.000 |"
    assert not any("spring twist" in line for line in lines)
    assert lines[-1].endswith("; sim: sim ended; recording TRUNCATED (disk full)")


# --- a recording the stack wrote ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """(the bag's folder, the twin's run it holds), written once for the tests below."""
    folder = tmp_path_factory.mktemp("urdf_report") / "run"
    return folder, write_twin_bag(folder, SETTINGS)


def test_the_report_is_the_tracking_of_the_recordings_arrays(bag):
    folder, run = bag
    rep = report.report_of(folder)
    e = run.x[:, 0] - run.extra["x_ref"][:, 0]
    link = rep["errors"]["link"]
    assert link["max_abs"] == pytest.approx(np.max(np.abs(e)), rel=1e-12)
    assert abs(link["signed"]) == link["max_abs"] and link["final"] == pytest.approx(e[-1], abs=1e-15)
    assert link["rms"] == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-12)
    held, t = run.current[:, 0], run.t
    motor = rep["currents"]["motor"]
    assert motor["peak_abs"] == pytest.approx(np.max(np.abs(held)), rel=1e-12)
    assert motor["rms"] == pytest.approx(np.sqrt(np.sum(held ** 2 * np.diff(t)) / (t[-1] - t[0])), rel=1e-9)
    twist = np.max(np.abs(run.x[:, 2] - run.x[:, 0]))
    assert rep["spring_twist"] == {"motor": pytest.approx(twist, rel=1e-12)}
    assert rep["controller"] == "lqr" and rep["system"] == "urdf" and rep["samples"] == len(run.t)
    assert list(rep["errors"]) == ["link"] and list(rep["currents"]) == ["motor"]   # the rotor is no link


def test_a_window_restricts_the_statistics(bag):
    folder, _ = bag
    whole = report.report_of(folder)
    late = report.report_of(folder, window=(0.4, 0.6))
    assert late["window"] == [0.4, 0.6] and late["errors"]["link"]["max_abs"] < whole["errors"]["link"]["max_abs"]


def test_the_report_is_written_as_strict_json_with_its_figure(bag, tmp_path):
    folder, _ = bag
    rep = report.analyse_recording(folder, plots=True, out=tmp_path / "out")
    text = (tmp_path / "out" / "report.json").read_text()
    json.loads(text, parse_constant=lambda name: pytest.fail(f"non-finite {name} in report.json"))
    assert (tmp_path / "out" / "tracking.png").stat().st_size > 1000
    md_text = report.markdown(rep)
    assert "| link |" in md_text and "| motor |" in md_text and "Largest spring twist" in md_text
    assert report_writer.default_out(folder) == folder


def test_a_recording_without_states_says_so(tmp_path):
    writer = BagWriter(tmp_path / "empty", storage_chunk_size=4096)
    writer.add_topic("/arm/controller_design", "std_msgs/msg/String", qos_profiles_yaml())
    writer.close()
    with pytest.raises(NotAnalysable) as caught:
        report.report_of(tmp_path / "empty")
    assert str(caught.value) == (f"{tmp_path / 'empty'}: no /joint_states in the recording (did the run start? see "
                                 "its run/logs)")


def test_the_figure_draws_each_links_error_and_each_motors_held_current(tmp_path):
    run = synthetic()
    data = report.plot(run, tmp_path, "urdf-hold")["tracking.png"]
    x, e = data["l1"]
    np.testing.assert_array_equal(x, run.t)
    np.testing.assert_array_equal(e, run.position[:, 0] - run.reference[:, 0])     # e = q − q̃, NaN unpaired
    assert set(data) == {"l1", "l2", "m1", "m2"}
    np.testing.assert_array_equal(data["m2"][1], run.current[:, 1])
    from PIL import Image
    with Image.open(tmp_path / "tracking.png") as image:
        assert image.size == (720, 540)                                        # 8 × 6 in at 90 dpi


def test_the_figures_axes_say_what_they_show_on_one_time_axis(tmp_path, monkeypatch):
    from arm_analysis import report_writer as rw
    figures = []
    monkeypatch.setattr(rw, "save_figure", lambda fig, path, data=None: figures.append(fig))
    report.plot(synthetic(), tmp_path, "urdf-hold")
    ax_e, ax_i = figures[0].axes[:2]
    assert (ax_e.get_ylabel(), ax_i.get_ylabel(), ax_i.get_xlabel()) == ("e = q − q̃ [rad or m]", "current [A]", "t [s]")
    assert ax_e.get_title() == "urdf-hold" and ax_e.get_shared_x_axes().joined(ax_e, ax_i)


def test_a_loaded_recording_is_reported_as_its_path_is(bag, tmp_path):
    from arm_analysis import load
    folder, _ = bag
    by_path = report.analyse_recording(folder, plots=False, out=tmp_path / "a")
    loaded = report.analyse_recording(load(folder), plots=False, out=tmp_path / "b")
    assert report_writer.dumps(by_path) == report_writer.dumps(loaded)
    assert (tmp_path / "a" / "report.md").read_text() == (tmp_path / "b" / "report.md").read_text()


def test_the_springs_are_listed_one_after_the_other():
    rep = {**analysis.analyse(synthetic()), "spring_twist": {"m2": 0.3, "m3": 0.125}}
    assert "Largest spring twist θ − q: m2 3.000e-01, m3 1.250e-01 (rad or m)." in report.markdown(rep)
