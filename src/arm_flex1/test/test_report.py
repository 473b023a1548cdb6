"""flex1's report reads a recording as the stack writes it: the twin's run written to an MCAP bag here, read back
through arm_analysis.load(), gives the step metrics of the twin's own arrays."""
import math

import numpy as np
import pytest

pytest.importorskip("mcap")
pytest.importorskip("rosbags.typesys")

from arm_analysis import load, report_writer  # noqa: E402
from arm_analysis.step_metrics import held_rms, step_metrics  # noqa: E402
from arm_flex1 import analysis, report  # noqa: E402
from flex1_recordings import CURRENT, DESIGN, Q, T_NS, realtime_recording, recording, write_twin_bag  # noqa: E402


def test_the_page_holds_the_step_the_design_and_the_run():
    rep = report.report_of(recording(T_NS, Q, CURRENT, DESIGN, {"scenario": "flex1-step",
                                                                "settings": {"Ts": 0.1, "duration": 1.0}}))
    rep.update(wall_s=0.5, steps_per_s=20.0)
    m = rep["step"]
    lines = report.markdown(rep).split("\n")
    assert lines[:6] == [
        "# flex1-step: LQR + gravity feedforward on the single flexible joint", "",
        "set point q1* = 1 rad, Ts = 0.1 s, duration 1.0 s, window [0, 1] s", "",
        "| overshoot % | rise 10-90 % [s] | settling 2 % [s] | final error [rad] | peak current [A] | RMS current [A] "
        "| final current / i* [A] | peak twist q1 − q2 [rad] |", "|---|---|---|---|---|---|---|---|"]
    assert lines[6] == (f"| {m['overshoot_pct']:.2f} | {m['rise_s']:.3f} | {m['settling_s']:.3f} | 0.000e+00 | 2 | "
                        f"{m['rms_current_a']:.4g} | {m['final_current_a']:.4g} / 0.5 | 0.05 |")
    assert lines[8] == ("K = [1.2346, 2.0, 3.0, 4.0] A per (rad, rad/s, rad, rad/s); Q = diag([100.0, 1.0, 1.0, "
                        "0.01]), R = 1.0; closed-loop poles of the linearisation: -1+2j, -3.5+0j")
    assert lines[7] == lines[9] == ""
    assert lines[10] == ("Run: 10 steps, 0.50 s wall (20 steps/s); rejected 0, saturated 0, stale 0, retransmits 0; "
                         "sim: ") and lines[11] == ""
    cut = report.markdown({**rep, "design": {}, "truncated": True, "truncation_reason": "killed"}).split("\n")
    assert cut[8].endswith("; recording TRUNCATED (killed)") and not any(line.startswith("K = ") for line in cut)
    assert report._num(None) == report._num(math.nan) == report._num(math.inf) == "not reached"
    assert report._num(1.23456) == "1.235" and report._num(1.23456, ".1f") == "1.2"


def test_the_report_of_a_recording_is_the_step_response_of_its_arrays(tmp_path):
    run, design = write_twin_bag(tmp_path / "run")
    rep = report.report_of(load(tmp_path / "run"))
    expected = step_metrics(run.t, run.x[:, 0], target=0.8)
    step = rep["step"]
    assert step["overshoot_pct"] == expected.overshoot_pct
    # The report's times are the stamps [ns] / 1e9, the twin's k·Ts: equal to the last bits only.
    assert step["rise_s"] == pytest.approx(expected.rise_time, rel=1e-12)
    assert step["settling_s"] == pytest.approx(expected.settling_time, rel=1e-12)
    assert step["final_error_rad"] == run.x[-1, 0] - 0.8
    assert step["peak_current_a"] == np.max(np.abs(run.current))
    assert step["rms_current_a"] == pytest.approx(held_rms(run.t, np.append(run.current[:, 0], 0.0)), rel=1e-12)
    assert step["final_current_a"] == run.current[-1, 0] and step["i_star_a"] == design["i_star"]
    assert rep["peak_twist_rad"] == np.max(np.abs(run.x[:, 0] - run.x[:, 2]))
    assert rep["design"]["K"] == design["K"] and rep["samples"] == len(run.t)
    text = report.markdown(rep)
    assert "| overshoot % |" in text and f"{step['peak_current_a']:.4g}" in text


def test_the_report_is_written_as_strict_json(tmp_path):
    write_twin_bag(tmp_path / "run")
    rep = report.analyse_recording(tmp_path / "run", window=(0.0, 0.05), plots=True, out=tmp_path / "out")
    assert math.isnan(rep["step"]["settling_s"])          # not settled 50 ms in: null in the file, NaN read back
    assert math.isnan(report_writer.read(tmp_path / "out")["step"]["settling_s"])
    assert "NaN" not in (tmp_path / "out" / "report.json").read_text()
    assert (tmp_path / "out" / "step.png").stat().st_size > 0


def test_a_real_time_runs_page_gives_its_loop_and_its_lockstep_twin():
    from arm_analysis import loop_timing
    rep = report.report_of(realtime_recording())
    lock = rep["realtime"]["lockstep_step"]
    lines = report.markdown(rep).split("\n")
    twin_line = next(line for line in lines if line.startswith("The lockstep twin of the same settings"))
    assert twin_line == (f"The lockstep twin of the same settings: overshoot {lock['overshoot_pct']:.2f} %, rise "
                         f"{lock['rise_s']:.3f} s, settling {lock['settling_s']:.3f} s, final error "
                         f"{lock['final_error_rad']:.3e} rad, peak current {lock['peak_current_a']:.4g} A.")
    assert loop_timing.markdown(rep["realtime"]["timing"]) in "\n".join(lines)
    rep["realtime"]["lockstep_step"], rep["settings"]["duration"] = None, 3600.0
    assert report.lockstep_line(rep).startswith("No twin beside it: the run's 3600 s are longer than the 300 s")
    assert report.lockstep_line(rep) in report.markdown(rep).split("\n")


def test_the_figure_is_the_angles_beside_the_set_point_and_the_held_current(tmp_path, monkeypatch):
    saved = []
    save = report_writer.save_figure
    monkeypatch.setattr(report.report_writer, "save_figure",
                        lambda fig, path, data=None: saved.append((path, fig)) or save(fig, path, data))
    run = analysis.from_recording(recording(T_NS, Q, CURRENT, DESIGN))
    data = report.plot(run, tmp_path, "a title")
    ((path, fig),) = saved
    assert path == tmp_path / "step.png" and tuple(fig.get_size_inches()) == (8.0, 6.0)
    angles, current = fig.axes
    assert angles.get_title() == "a title" and angles.get_ylabel() == "angle [rad]"
    assert [t.get_text() for t in angles.get_legend().get_texts()] == ["link q1", "motor q2", "set point"]
    assert np.array_equal(data["step.png"]["link q1"][1], Q[:, 0]) and np.array_equal(data["step.png"]["motor q2"][1],
                                                                                      Q[:, 1])
    assert list(data["step.png"]["set point"][1]) == [1.0, 1.0]
    assert (current.get_ylabel(), current.get_xlabel()) == ("current [A]", "t [s]")
    assert np.array_equal(data["step.png"]["current"][1], CURRENT)
    assert current.get_lines()[0].get_drawstyle() == "steps-post"
    assert [line.get_linewidth() for line in angles.get_lines()[1:]] == [0.8, 0.8]    # the motor, the set point
    assert angles.get_shared_x_axes().joined(angles, current)
    assert angles.get_position().height == pytest.approx(2 * current.get_position().height, rel=0.02)
    for ax in (angles, current):
        assert ax.xaxis.get_gridlines()[0].get_visible() and ax.xaxis.get_gridlines()[0].get_alpha() == 0.3


def test_a_page_without_ts_gives_the_default_and_a_real_time_section_between_blank_lines():
    rep = report.report_of(realtime_recording())
    rep["settings"] = {k: v for k, v in rep["settings"].items() if k != "Ts"}
    lines = report.markdown(rep).split("\n")
    assert lines[0] == "# unknown: LQR + gravity feedforward on the single flexible joint"
    assert ", Ts = 0.001 s, duration 0.5 s," in lines[2]
    at = lines.index(report.lockstep_line(rep))
    assert lines[at - 2] == loop_timing_paragraph(rep)[-1] and lines[at - 1] == lines[at + 1] == ""
    assert lines[at + 2].startswith("Run: ")


def loop_timing_paragraph(rep):
    from arm_analysis import loop_timing
    return loop_timing.markdown(rep["realtime"]["timing"]).split("\n")


def test_a_loaded_recording_is_reported_with_its_figure_by_default(tmp_path):
    write_twin_bag(tmp_path / "run")
    rep = report.analyse_recording(load(tmp_path / "run"), out=tmp_path / "out")
    written = report_writer.read(tmp_path / "out")
    assert written["samples"] == rep["samples"] == 1001 and written["step"]["rise_s"] == rep["step"]["rise_s"]
    assert (tmp_path / "out" / "step.png").stat().st_size > 0 and rep["system"] == "flex1"
    assert report.STREAMS is True                      # a long recording's path goes to arm_flex1.streamed
