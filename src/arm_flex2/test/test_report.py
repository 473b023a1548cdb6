"""flex2's report of a run (arm_flex2.report): report.md's tables and text, and figures that show the recorded
curves."""
import math

import numpy as np
import pytest

from arm_flex2.analysis import Flex2Recording, analyse
from arm_flex2.report import draw_plots, markdown


def synthetic_recording(offset=0.0):
    t = np.linspace(0, 20, 2001)
    x_ref = np.tile([math.pi / 3, 0, math.pi / 2, 0, math.pi / 3, 0, math.pi / 2, 0], (len(t), 1))
    x = x_ref + np.outer(np.exp(-t), np.arange(1, 9)) * 1e-2
    x[:, 0] += offset
    torque = np.column_stack([np.full(len(t), 800.0), np.full(len(t), 400.0)])
    info = {"scenario": "flex2-point", "settings": {"controller": "pd", "reference": "point", "variant": "published",
                                                   "m2": 1.0, "L2": 0.8, "gains": "published", "k_t": 0.8},
            "window": [15.0, 20.0]}
    return Flex2Recording(t, x, x_ref, torque, info, [], None, False, "", 0)


def known_report(**extra):
    """A report as analyse writes it, of known numbers."""
    errors = {f"e{i}": {"signed": v, "max_abs": abs(v)}
              for i, v in enumerate((0.0202299, 6e-6, 0.0054398, -6e-7, -0.0186169, -6e-7, -0.0028811, 6e-7), 1)}
    report = {"scenario": "flex2-point", "controller": "pd", "error_definition": "x - x_ref",
              "settings": {"variant": "published", "command": "policy", "gains": "published", "Ts": 0.001,
                           "duration": 20.0, "m2": 1.0, "L2": 0.8},
              "window": [15.0, 20.0], "errors": errors,
              "currents": {"peak_abs_A": [2.2e6, 1.5e6], "steady_A": [1179.2, 1768.9]},
              "steps": 20000, "wall_s": 61.234, "steps_per_s": 326.6,
              "counts": {"rejected": 1, "stale": 2, "retransmits": 3}, "sim_message": "run complete",
              "truncated": False, "truncation_reason": ""}
    report.update(extra)
    return report


PUBLISHED = {"e1": {"published": 0.02022, "relative_difference": 0.000490}, "e2": {"published": 0.000006},
             "e3": {"published": 0.005444, "relative_difference": -0.000772}, "e8": {"published": 0.0}}


def twin_rows():
    return {"e1": {"run": 0.02, "twin": 0.019, "difference": 0.001, "rms_run": 0.5, "rms_twin": 0.4}}


@pytest.fixture
def figures(monkeypatch):
    """Every figure the report saves: (file name, figure)."""
    from arm_flex2 import report as rep
    saved = []
    save = rep.report_writer.save_figure
    monkeypatch.setattr(rep.report_writer, "save_figure",
                        lambda fig, path, data=None: saved.append((path.name, fig)) or save(fig, path, data))
    return saved


def test_the_error_table_sets_ours_beside_the_published_value():
    from arm_flex2.report import error_table
    assert error_table(known_report(published=PUBLISHED)).split("\n") == [
        "| error | ours | published | relative difference |", "|---|---|---|---|",
        "| e1 | 0.0202299 | 0.02022 | +0.05 % |",
        "| e2 | 6e-06 | 6e-06 | ×1 (order of magnitude only) |",     # a velocity: its order only
        "| e3 | 0.0054398 | 0.005444 | -0.08 % |",
        "| e4 | -6e-07 | – | – |", "| e5 | -0.0186169 | – | – |", "| e6 | -6e-07 | – | – |",
        "| e7 | -0.0028811 | – | – |",
        "| e8 | 6e-07 | 0 | ×nan (order of magnitude only) |"]
    assert error_table(known_report()).split("\n")[2] == "| e1 | 0.0202299 | – | – |"


def test_the_whole_run_line_gives_the_transients_peaks_and_rms():
    from arm_flex2.report import whole_run_line
    whole = {"peak_abs": {"e1": 1.04719, "e3": 1.5708}, "rms": {"e1": 0.123456, "e3": 0.2}}
    assert whole_run_line(whole) == "Over the whole run: peak |e| e1 1.047, e3 1.571; RMS e1 0.1235, e3 0.2."


def test_the_page_is_the_runs_settings_errors_currents_and_counts():
    from arm_flex2.report import error_table, whole_run_line
    report = known_report(published=PUBLISHED)
    assert markdown(report).split("\n") == [
        "# flex2-point: pd", "",
        "variant `published`, command `policy`, gains `published`, Ts = 0.001 s, duration 20.0 s, m2 = 1.0, L2 = 0.8",
        "",
        "Largest signed error over t ∈ [15, 20] s, e = x - x_ref (the reading the published tables need, "
        "docs/flex2-model.md). Velocity errors (e2, e4, e6, e8) sit at the 1e-6 level of the slowest pole and "
        "compare by order of magnitude only.", "",
        *error_table(report).split("\n"), "",
        "Motor currents: peak |U| = 2.2e+06 / 1.5e+06 A, at the end 1179 / 1769 A.", "",
        "Run: 20000 steps, 61.23 s wall (327 steps/s); rejected 1, stale 2, retransmits 3; sim: run complete", ""]
    whole = {"peak_abs": {"e1": 1.0}, "rms": {"e1": 0.5}}
    lines = markdown(known_report(whole_run=whole, truncated=True, truncation_reason="killed")).split("\n")
    assert lines[-4:] == [whole_run_line(whole), "",
                          "Run: 20000 steps, 61.23 s wall (327 steps/s); rejected 1, stale 2, retransmits 3; sim: "
                          "run complete; recording TRUNCATED (killed)", ""]


def test_the_page_adds_the_drive_and_the_real_time_sections_when_the_run_has_them(monkeypatch):
    from arm_flex2 import report as rep
    monkeypatch.setattr(rep, "drive_text", lambda report: "THE DRIVE")
    monkeypatch.setattr(rep, "realtime_text", lambda report: "THE LOOP")
    lines = markdown(known_report(drive={}, realtime={})).split("\n")
    assert lines[-6:-1] == ["THE DRIVE", "", "THE LOOP", "", lines[-2]] and lines[-2].startswith("Run: ")


def test_the_drive_text_is_the_drives_table_and_the_errors_beside_the_ideal_source():
    from arm_analysis import drive as drive_analysis
    from arm_flex2.analysis import twin_table
    from arm_flex2.report import drive_text
    drive = {"motors": ["motor1", "motor2"], **{k: [1.0, 2.0] for k in (
        "tracking_error_rms_A", "tracking_error_max_A", "voltage_saturated_s", "current_limited_s", "peak_voltage_V",
        "peak_power_W", "energy_drawn_J", "energy_regenerated_J", "copper_loss_J")}}
    settings = {"mode": "electrical", "k_t": 0.6}
    table = drive_analysis.markdown(drive, settings, 0.6)
    assert "k_b = 0.6 V·s/rad" in table                               # the model's k_t, as the drive's k_b
    report = known_report(drive=dict(drive, ideal=None), settings=settings)
    assert drive_text(report) == table
    report["drive"]["ideal"] = twin_rows()
    assert drive_text(report) == (table + "\n\nThe arm's errors against the ideal current source (the same settings "
                                  "with mode=ideal; window statistic and whole-run RMS):\n\n"
                                  + twin_table(twin_rows(), "this drive", "ideal"))


def test_a_run_longer_than_a_twin_says_why_it_has_none():
    from arm_sim.twin import LONGEST_TWIN_S
    from arm_flex2.report import no_twin_line
    assert no_twin_line(known_report(settings={"duration": LONGEST_TWIN_S})) == ""
    assert no_twin_line(known_report(settings={})) == ""
    line = no_twin_line(known_report(settings={"duration": 3600.0}))
    assert line == ("\n\nNo twin beside it: the run's 3600 s are longer than the 300 s a twin is run for (it holds "
                    "every step in memory).")


def test_the_realtime_text_is_the_loops_timing_and_the_errors_beside_the_lockstep_run():
    from arm_analysis import loop_timing
    from arm_flex2.analysis import twin_table
    from arm_flex2.report import realtime_text
    timing = {"Ts": 0.001, "steps": 10, "counts": {"on_time": 9, "late": 1, "too_late": 0, "lost": 0},
              "fractions": {"on_time": 0.9, "late": 0.1, "too_late": 0.0, "lost": 0.0}, "held_steps": 0,
              "latency_s": {"median": 1e-4, "p99": 2e-4, "max": 3e-4},
              "period_s": {"mean": 1e-3, "std": 1e-5, "min": 9e-4, "max": 1.1e-3}, "tick_late_s": {"p99": 1e-5},
              "realtime_factor": 1.0, "lockstep": None}
    assert realtime_text(known_report(realtime=timing)) == loop_timing.markdown(timing)
    timing["lockstep"] = twin_rows()
    assert realtime_text(known_report(realtime=timing)) == (
        loop_timing.markdown(timing) + "\n\n" + twin_table(twin_rows(), "real-time", "lockstep (same settings)"))


def test_every_plot_shows_the_recorded_curves(tmp_path):
    rec = synthetic_recording()
    report = analyse(rec)
    data = draw_plots(rec, report, tmp_path)
    assert set(data) == {"errors_position.png", "errors_velocity.png", "errors_steady.png", "angles_currents.png"}
    for name in data:
        assert (tmp_path / name).stat().st_size > 1000
    x, y = data["errors_position.png"]["e3"]
    assert np.array_equal(x, rec.t) and np.array_equal(y, rec.errors[:, 2])
    x, y = data["errors_velocity.png"]["e8"]
    assert np.array_equal(y, rec.errors[:, 7])
    x, y = data["errors_steady.png"]["e1"]
    assert x.min() >= 15.0 and np.array_equal(y, rec.errors[rec.t >= 15.0, 0])
    x, y = data["angles_currents.png"]["U1"]
    assert np.allclose(y, 1000.0)          # 800 N·m / k_t
    assert "| e1 |" in markdown(report)


def test_the_figures_are_the_dissertations_with_their_titles_and_axes(tmp_path, figures):
    rec = synthetic_recording()
    report = analyse(rec)
    draw_plots(rec, report, tmp_path)
    by_name = dict(figures)
    assert list(by_name) == ["errors_position.png", "errors_velocity.png", "errors_steady.png", "angles_currents.png"]
    for name, label, legend in (("errors_position.png", "(a) position errors [rad]", ["e1", "e3", "e5", "e7"]),
                                ("errors_velocity.png", "(b) velocity errors [rad/s]", ["e2", "e4", "e6", "e8"]),
                                ("errors_steady.png", "(c) steady state (window) [rad]", ["e1", "e3", "e5", "e7"])):
        fig = by_name[name]
        (ax,) = fig.axes
        assert tuple(fig.get_size_inches()) == (8.0, 4.5)
        assert ax.get_title() == f"flex2-point pd: {label}" and ax.get_xlabel() == "t [s]"
        assert [t.get_text() for t in ax.get_legend().get_texts()] == legend
        assert ax.xaxis.get_gridlines()[0].get_visible() and ax.xaxis.get_gridlines()[0].get_alpha() == 0.3
    steady = by_name["errors_steady.png"].axes[0].get_lines()[0].get_xdata()
    assert steady.min() >= 15.0 and steady.max() <= 20.0 and len(steady) == 501
    fig = by_name["angles_currents.png"]
    angles, currents = fig.axes
    assert tuple(fig.get_size_inches()) == (8.0, 6.0)
    assert angles.get_title() == "flex2-point pd: angles and motor currents" and angles.get_ylabel() == "angle [rad]"
    assert [t.get_text() for t in angles.get_legend().get_texts()] == ["theta1", "theta2", "thetaM1", "thetaM2"]
    assert [np.array_equal(line.get_ydata(), rec.x[:, c]) for line, c in zip(angles.get_lines(), (0, 2, 4, 6))] == \
        [True] * 4
    assert currents.get_ylabel() == "current [A]" and currents.get_xlabel() == "t [s]"
    assert currents.get_yscale() == "symlog" and currents.yaxis.get_transform().linthresh == 10
    assert [t.get_text() for t in currents.get_legend().get_texts()] == ["U1", "U2"]
    assert np.allclose(currents.get_lines()[1].get_ydata(), 500.0)            # 400 N·m / k_t
    for ax in (angles, currents):
        assert ax.xaxis.get_gridlines()[0].get_visible() and ax.xaxis.get_gridlines()[0].get_alpha() == 0.3


def test_a_run_with_a_drive_draws_its_errors_beside_the_ideal_twins(tmp_path, monkeypatch):
    from arm_analysis.drive import DriveTrace
    from arm_flex2 import report as rep
    from arm_flex2.analysis import ERROR_SIGN
    drawn = []
    monkeypatch.setattr(rep.drive_analysis, "plot", lambda *args: drawn.append(args))
    rec = synthetic_recording()
    report = analyse(rec)
    rec.drive = DriveTrace(rec.t[:-1], ["motor1", "motor2"], {})
    report["settings"] = {"reference": "point", "controller": "pd", "duration": 0.02, "Ts": 0.002}
    twin = rep.flex2_analysis.twin_run({**report["settings"], "mode": "ideal"})
    rep.draw_plots(rec, report, tmp_path)
    ((trace, Ts, title, path, data, errors),) = drawn
    assert trace is rec.drive and Ts == 0.002 and title == "flex2-point pd" and path == tmp_path / "drive.png"
    assert list(errors) == ["e1 this drive", "e3 this drive", "e1 ideal", "e3 ideal"]
    assert np.array_equal(errors["e3 this drive"][1], rec.errors[:, 2]) and errors["e1 this drive"][0] is rec.t
    assert np.array_equal(errors["e3 ideal"][1], ERROR_SIGN * (twin.x - twin.extra["x_ref"])[:, 2])
    assert set(data) == {"errors_position.png", "errors_velocity.png", "errors_steady.png", "angles_currents.png"}
    report["settings"] = {"reference": "nowhere"}                                # no twin: this drive's alone
    rep.draw_plots(rec, report, tmp_path)
    assert list(drawn[-1][5]) == ["e1 this drive", "e3 this drive"] and drawn[-1][1] == 1e-3


def test_a_recording_is_reported_beside_its_published_column_and_written(tmp_path, make_recording):
    from arm_analysis import report_writer
    from arm_flex2 import report as rep
    from arm_flex2.published_tables import TABLE3
    t_ns = np.arange(201) * 100_000_000
    x_ref = np.tile([math.pi / 3, 0, math.pi / 2, 0, math.pi / 3, 0, math.pi / 2, 0], (201, 1))
    x = x_ref + 0.02
    info = {"scenario": "flex2-point", "window": [15.0, 20.0],
            "settings": {"controller": "pd", "reference": "point", "variant": "published", "gains": "published",
                         "m2": 1.0, "L2": 0.8, "k_t": 0.8}}
    rec = make_recording(t_ns, x, x_ref, run_info=info)
    report = rep.report_of(rec)
    assert report["published"]["e1"]["published"] == TABLE3["pd"]["e1"]
    assert report["published"]["e1"]["ours"] == pytest.approx(0.02)
    assert "published" not in rep.report_of(make_recording(t_ns, x, x_ref, run_info={**info, "settings": {
        **info["settings"], "variant": "physical"}}))
    assert "published" not in rep.report_of(make_recording(t_ns, x, x_ref))     # a foreign recording
    written = rep.analyse_recording(rec, plots=False, out=tmp_path / "out")
    assert report_writer.dumps(written) == report_writer.dumps(report)     # the same numbers (NaN: no wall time)
    assert report_writer.read(tmp_path / "out")["errors"] == report["errors"]
    assert (tmp_path / "out" / "report.md").read_text() == markdown(report)
    assert not list((tmp_path / "out").glob("*.png"))
    rep.analyse_recording(rec, window=(1.0, 2.0), out=tmp_path / "plots")
    assert sorted(p.name for p in (tmp_path / "plots").glob("*.png")) == [
        "angles_currents.png", "errors_position.png", "errors_steady.png", "errors_velocity.png"]
    assert report_writer.read(tmp_path / "plots")["window"] == [1.0, 2.0]
    assert rep.__all__ == ["markdown", "error_table", "draw_plots", "analyse_recording", "report_of",
                           "POSITION_ERRORS"]
