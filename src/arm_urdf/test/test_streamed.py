"""The report of a long run of an arm from a URDF read stretch by stretch (arm_urdf.streamed) against the report
of the same recording loaded whole (arm_urdf.analysis.analyse, the oracle): the largest values and the final
errors to the last digit, the RMS and the times within the rounding of their sums, however the run is cut."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("mcap")
pytest.importorskip("rosbags.typesys")

from arm_analysis import load, recording_chunks  # noqa: E402
from arm_analysis.report_writer import dumps  # noqa: E402
from arm_analysis.recording import NotAnalysable  # noqa: E402
from arm_urdf import analysis, streamed  # noqa: E402
from urdf_runs import SETTINGS, write_twin_bag  # noqa: E402

STATISTICS = ("errors", "currents", "spring_twist")


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """A 0.6 s run of the elastic flex1 arm whose motor is held at its 2 A limit in the move."""
    folder = tmp_path_factory.mktemp("urdf_long") / "run"
    write_twin_bag(folder, {**SETTINGS, "current_limit": 2.0})
    return folder


@pytest.fixture
def short_stretches(monkeypatch):
    """Stretches of 50 ms, each handed on 10 ms past its end: the 0.6 s run is thirteen of them; the plots keep
    five bins of each."""
    monkeypatch.setattr(streamed, "CHUNK_S", 0.05)
    monkeypatch.setattr(streamed, "PLOT_BINS", 5)
    monkeypatch.setattr(recording_chunks, "MARGIN_S", 0.01)


def assert_same_report(streamed_report: dict, whole: dict) -> None:
    for name, e in whole["errors"].items():
        got = streamed_report["errors"][name]
        assert (got["max_abs"], got["signed"], got["final"]) == (e["max_abs"], e["signed"], e["final"])
        assert got["rms"] == pytest.approx(e["rms"], rel=1e-12)
    for name, c in whole["currents"].items():
        got = streamed_report["currents"][name]
        assert got["peak_abs"] == c["peak_abs"]
        assert got["rms"] == pytest.approx(c["rms"], rel=1e-12)
        assert got["at_limit_s"] == pytest.approx(c["at_limit_s"], rel=1e-12, abs=1e-15)
    assert streamed_report["spring_twist"] == whole["spring_twist"]
    rest = {k: v for k, v in whole.items() if k not in STATISTICS}
    assert dumps({k: streamed_report[k] for k in rest}) == dumps(rest)   # window, samples, steps, statuses


@pytest.mark.parametrize("window", [None, (0.1, 0.35), (0.2, 0.21), (0.2, 0.201), (0.45, 5.0), (-1.0, 0.6)])
def test_a_long_runs_report_is_the_whole_runs(bag, short_stretches, window):
    whole = analysis.analyse(analysis.from_recording(load(bag)), window)
    got, plotted = streamed.analyse_long(bag, window)
    assert len(list(recording_chunks.chunks(bag, streamed.CHUNK_S))) == 13
    assert_same_report(got, whole)
    if window is None:   # the statistic that pairs each step with the next, across the stretches' edges
        assert whole["currents"]["motor"]["at_limit_s"] > 0.01


def test_the_plots_draw_a_subset_of_the_runs_rows_with_every_extreme(bag, short_stretches):
    run = analysis.from_recording(load(bag))
    _, plotted = streamed.analyse_long(bag)
    rows = np.searchsorted(run.t, plotted.t)
    assert len(plotted.t) < len(run.t) and np.array_equal(run.t[rows], plotted.t)
    assert np.array_equal(run.position[rows], plotted.position)
    assert np.array_equal(run.current[rows], plotted.current, equal_nan=True)   # no current after the last step
    e, drawn = run.position - run.reference, plotted.position - plotted.reference
    assert np.nanmax(e[:, 0]) in drawn[:, 0] and np.nanmin(e[:, 0]) in drawn[:, 0]


def test_the_plots_rows_keep_no_stretchs_recording(bag, short_stretches, monkeypatch):
    kept = []
    monkeypatch.setattr(streamed.Gathered, "add", lambda self, part, add=streamed.Gathered.add: (
        add(self, part), kept.append(self))[0])
    _, plotted = streamed.analyse_long(bag)
    rows = kept[-1].rows
    assert len(rows) == 13 and all(row.rec is None for row in rows)   # their messages are let go
    assert plotted.rec is not None                                    # the last stretch's describes the run


def test_a_recording_of_one_stretch_is_analysed_whole(bag):
    whole = analysis.analyse(analysis.from_recording(load(bag)))
    got, plotted = streamed.analyse_long(bag)
    assert dumps(got) == dumps(whole) and len(plotted.t) == whole["samples"]


def test_a_window_without_two_states_is_refused(bag, short_stretches):
    with pytest.raises(NotAnalysable, match=rf"^{re.escape(str(bag))}: fewer than two states in the window "
                                            r"\[0.6, 0.6\] s$"):
        streamed.analyse_long(bag, (0.6, 9.0))


@pytest.mark.parametrize("window", [(0.2, 0.5), None])
def test_the_scenarios_window_else_the_whole_run_is_the_default(tmp_path, short_stretches, window):
    folder = tmp_path / "run"
    write_twin_bag(folder, SETTINGS, window)
    whole = analysis.analyse(analysis.from_recording(load(folder)))
    got, _ = streamed.analyse_long(folder)
    assert got["window"] == whole["window"] == list(window or (0.0, 0.6))
    assert_same_report(got, whole)


def test_a_window_edge_holds_a_stamp_a_nanosecond_outside_and_a_spring_needs_both_its_joints():
    from urdf_runs import FakeRecording, synthetic
    run = synthetic(FakeRecording())
    edges = (0.1 - 1e-9, 0.3 + 1e-9)
    run.t[1], run.t[3] = edges[0] - streamed.WINDOW_SLACK, edges[1] + streamed.WINDOW_SLACK
    gathered = streamed.Gathered(run, edges, {"m2": "l2", "m1": "nowhere"})
    gathered.add(run)
    assert gathered.samples == 3 and set(gathered.twist) == {"m2"}


def synthetic():
    """Two links and an elastic motor's rotor (m2) over five steps of 0.1 s; no reference at t = 0.2 for l1, the
    last held current NaN, motor m1 limited to 2.5 A."""
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    position = np.array([[0.0, 1.0, 1.0], [0.1, 1.2, 1.1], [0.3, 1.1, 1.4], [0.2, 0.9, 0.8], [0.25, 1.0, 1.0]])
    reference = np.array([[0.0, 1.0, 1.0], [0.2, 1.0, 1.0], [np.nan, 1.0, 1.0], [0.25, 1.0, 1.0],
                          [0.25, 1.0, 1.0]])
    current = np.array([[1.0, -2.0], [3.0, 0.5], [-4.0, 0.5], [2.0, -1.0], [np.nan, np.nan]])
    return t, position, reference, current


@pytest.mark.parametrize("cuts", [(), (1,), (2,), (4,), (1, 2), (1, 3), (2, 3, 4), (1, 2, 3, 4)])
def test_the_gathered_statistics_are_the_whole_runs_however_the_run_is_cut(cuts):
    t, position, reference, current = synthetic()
    whole = analysis.UrdfRun(t, position, reference, current, ("l1", "l2", "m2"), ("m1", "m2"), 2, None)
    everything = np.ones(len(t), dtype=bool)
    limits = np.array([2.5, math.inf])
    errors, currents = streamed.LinkErrors(2), streamed.HeldCurrents(limits)
    for part in np.split(np.arange(len(t)), cuts):
        errors.add((position[part] - reference[part])[:, :2])
        currents.add(t[part], current[part])
    expected = analysis.link_errors(whole, everything)
    for name, got in errors.report(("l1", "l2")).items():
        assert got == pytest.approx(expected[name], rel=1e-15)
    expected = analysis.motor_currents(whole, everything, limits)
    for name, got in currents.report(("m1", "m2")).items():
        assert got == pytest.approx(expected[name], rel=1e-15)


def test_nothing_gathered_is_nan_and_a_tie_keeps_the_earlier_sign():
    errors, currents = streamed.LinkErrors(1), streamed.HeldCurrents(np.array([1.0]))
    errors.add(np.array([[np.nan]]))
    currents.add(np.array([]), np.zeros((0, 1)))
    assert all(math.isnan(v) for v in errors.report(("l",))["l"].values())
    assert math.isnan(currents.report(("m",))["m"]["peak_abs"]) and math.isnan(currents.report(("m",))["m"]["rms"])
    errors.add(np.array([[-2.0], [1.0]]))
    errors.add(np.array([[2.0], [0.5]]))
    assert errors.report(("l",))["l"] == {"max_abs": 2.0, "signed": -2.0, "rms": pytest.approx(math.sqrt(9.25 / 4)),
                                          "final": 0.5}
    currents.add(np.array([0.0]), np.array([[3.0]]))   # one sample: no step held yet
    assert math.isnan(currents.report(("m",))["m"]["peak_abs"]) and currents.report(("m",))["m"]["at_limit_s"] == 0
    currents.add(np.array([0.5, 1.5]), np.array([[-1.0], [7.0]]))
    assert currents.report(("m",))["m"] == {"peak_abs": 3.0, "rms": pytest.approx(math.sqrt((9 * 0.5 + 1) / 1.5)),
                                            "at_limit_s": 1.5}
