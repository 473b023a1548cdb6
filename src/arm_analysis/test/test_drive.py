"""What the electrical drive did (arm_analysis.drive): a /arm/drive series labelled as the driver labels it
(`<quantity>/<motor>`, arm_motor_drive.electrical.PERIOD_QUANTITIES), with values whose figures are worked out here
by hand; the table, and the figure's curves."""
import math

import numpy as np
import pytest

from arm_analysis import drive, report_writer
from arm_analysis.recording import NotAnalysable, Series
from arm_motor_drive.electrical import PERIOD_QUANTITIES
from arm_motor_drive.parameters import DRIVER_PARAMETERS

TS = 1e-3
# Four steps the plant ran (stamps 0..3 ms) and the driver's answer to the final state (4 ms), for two motors.
VALUES = {
    "i_ref":         [[1.0, 0.5], [2.0, 0.5], [3.0, -0.5], [-4.0, 0.0], [99.0, 99.0]],
    "i_mean":        [[1.1, 0.5], [1.9, 0.6], [3.0, -0.5], [-3.5, 0.0], [0.0, 0.0]],
    "i_end":         [[1.0, 0.5], [2.0, 0.5], [3.0, -0.5], [-4.0, 0.0], [0.0, 0.0]],
    "v_mean":        [[10.0, 1.0], [-30.0, 2.0], [20.0, 1.0], [5.0, 0.0], [999.0, 0.0]],
    "v_saturated_s": [[0.0, 0.0], [1e-4, 0.0], [2e-4, 0.0], [0.0, 0.0], [9.0, 9.0]],
    "energy_j":      [[0.002, 0.001], [-0.003, 0.001], [0.004, -0.001], [0.001, 0.0], [9.0, 9.0]],
    "copper_j":      [[1e-4, 1e-5], [2e-4, 1e-5], [3e-4, 1e-5], [4e-4, 0.0], [9.0, 9.0]],
}


def drive_series(motors=("m1", "m2")):
    names = [f"{q}/{m}" for q in reversed(PERIOD_QUANTITIES) for m in motors]   # any order: taken by name
    effort = np.column_stack([np.array(VALUES[n.split("/")[0]])[:, motors.index(n.split("/")[1])] for n in names])
    return Series("/arm/drive", np.arange(5, dtype=np.int64) * 1_000_000, tuple(names), {"effort": effort})


def test_the_trace_keeps_the_steps_the_plant_ran_by_quantity_and_motor():
    assert set(VALUES) == set(PERIOD_QUANTITIES)
    trace = drive.drive_trace(drive_series(), t_end_ns=4_000_000)
    assert trace.motors == ["m1", "m2"] and trace.t.tolist() == [0.0, 0.001, 0.002, 0.003]
    for q in PERIOD_QUANTITIES:
        np.testing.assert_array_equal(trace.values[q], VALUES[q][:4])
    assert drive.drive_trace(Series("/arm/drive", np.zeros(0, np.int64), (), {"effort": np.zeros((0, 0))}), 0) is None
    partial = drive_series()
    keep = [i for i, n in enumerate(partial.names) if not n.startswith("copper_j/")]
    with pytest.raises(NotAnalysable, match="copper_j"):
        drive.drive_trace(Series("/arm/drive", partial.stamps_ns, tuple(partial.names[i] for i in keep),
                                 {"effort": partial.effort[:, keep]}), 4_000_000)


def test_the_report_by_hand():
    r = drive.drive_report(drive.drive_trace(drive_series(), 4_000_000), TS, current_limit=3.0)
    assert r["motors"] == ["m1", "m2"] and r["steps"] == 4
    # m1's tracking errors 0.1, −0.1, 0, 0.5 A; m2's 0, 0.1, 0, 0 A.
    assert r["tracking_error_rms_A"] == pytest.approx([math.sqrt(0.27 / 4), math.sqrt(0.01 / 4)])
    assert r["tracking_error_max_A"] == pytest.approx([0.5, 0.1])
    assert r["voltage_saturated_s"] == pytest.approx([3e-4, 0.0])
    assert r["current_limited_s"] == pytest.approx([2 * TS, 0.0])        # |i_ref| ≥ 3 A at steps 2 and 3
    assert r["peak_voltage_V"] == [30.0, 2.0]
    assert r["peak_power_W"] == pytest.approx([4.0, 1.0])                 # the step's energy over Ts
    assert r["energy_drawn_J"] == pytest.approx([0.007, 0.002])
    assert r["energy_regenerated_J"] == pytest.approx([0.003, 0.001])
    assert r["copper_loss_J"] == pytest.approx([1e-3, 3e-5])
    unlimited = drive.drive_report(drive.drive_trace(drive_series(), 4_000_000), TS, current_limit=math.inf)
    assert unlimited["current_limited_s"] == [0.0, 0.0]
    assert all(type(x) is float for key in r if key not in ("motors", "steps") for x in r[key])


def test_the_table_names_the_drive_and_gives_each_figure_per_motor():
    report = drive.drive_report(drive.drive_trace(drive_series(), 4_000_000), TS, current_limit=3.0)
    settings = {"mode": "electrical", "R_a": 2.5, "L_a": 0.004, "V_s": 48.0, "pwm_hz": 10_000.0,
                "bandwidth_hz": 500.0}
    lines = drive.markdown(report, settings, k_t=0.7).split("\n")
    assert lines[0] == ("Electrical drive (`electrical`): R_a = 2.5 Ω, L_a = 0.004 H, k_b = 0.7 V·s/rad, V_s = 48 V, "
                        "PWM 10000 Hz, current-loop bandwidth 500 Hz.")
    assert lines[1:4] == ["", "| | m1 | m2 |", "|---|---|---|"]
    assert lines[4] == "| current tracking error, RMS [A] | 0.2598 | 0.05 |"
    assert lines[-1] == "| copper loss [J] | 0.001 | 3e-05 |"
    assert [line.split(" | ")[0] for line in lines[4:]] == [
        "| current tracking error, RMS [A]", "| current tracking error, max [A]", "| time at the supply voltage [s]",
        "| time at the current limit [s]", "| peak mean voltage [V]", "| peak electrical power [W]",
        "| energy drawn [J]", "| energy regenerated [J]", "| copper loss [J]"]
    # Without them in the settings: the driver's defaults, and k_b from k_t.
    defaults = {p.name: p.default for p in DRIVER_PARAMETERS}
    assert drive.markdown(report, {"k_b": 0.9}, k_t=0.7).split("\n")[0] == (
        f"Electrical drive (`{defaults['mode']}`): R_a = {defaults['R_a']:g} Ω, L_a = {defaults['L_a']:g} H, "
        f"k_b = 0.9 V·s/rad, V_s = {defaults['V_s']:g} V, PWM {defaults['pwm_hz']:g} Hz, current-loop bandwidth "
        f"{defaults['bandwidth_hz']:g} Hz.")


def figure_of(monkeypatch, *args, **kwargs):
    """The figure `drive.plot` saves, and the data behind its curves."""
    saved = {}
    real = report_writer.save_figure

    def spy(fig, path, data=None):
        saved["fig"] = fig
        return real(fig, path, data)
    monkeypatch.setattr(report_writer, "save_figure", spy)
    data = {}
    drive.plot(*args, data=data, **kwargs)
    return saved["fig"], data


def test_the_figure_shows_current_voltage_power_and_the_errors(tmp_path, monkeypatch):
    from PIL import Image
    trace = drive.drive_trace(drive_series(), 4_000_000)
    t = np.array([0.0, 0.001])
    errors = {"e1 with the drive": (t, [0.1, 0.2]), "e1 ideal source": (t, [0.1, 0.15])}
    fig, data = figure_of(monkeypatch, trace, TS, "flex2-point", tmp_path / "drive.png", errors=errors)
    curves = data["drive.png"]
    for m, motor in enumerate(("m1", "m2")):
        np.testing.assert_array_equal(curves[f"i_ref {motor}"][1], trace.values["i_ref"][:, m])
        np.testing.assert_array_equal(curves[f"i {motor}"][1], trace.values["i_mean"][:, m])
        np.testing.assert_array_equal(curves[f"V {motor}"][1], trace.values["v_mean"][:, m])
        np.testing.assert_allclose(curves[f"P {motor}"][1], trace.values["energy_j"][:, m] / TS)
        np.testing.assert_array_equal(curves[f"P {motor}"][0], trace.t)
    np.testing.assert_array_equal(curves["e1 ideal source"][1], [0.1, 0.15])
    axes = fig.axes
    assert [ax.get_ylabel() for ax in axes] == ["current [A]", "voltage [V]", "power [W]", "error [rad]"]
    assert axes[0].get_title() == "flex2-point: electrical drive" and axes[-1].get_xlabel() == "t [s]"
    styles = {line.get_label(): line.get_linestyle() for ax in axes for line in ax.get_lines()}
    assert styles["i m1"] == styles["e1 ideal source"] == "--" and styles["i_ref m1"] == styles["e1 with the drive"]
    assert all(ax.get_legend() is not None for ax in axes)
    with Image.open(tmp_path / "drive.png") as image:
        assert image.size == (720, 900)                     # 8 × 10 in at 90 dpi
    fig, _ = figure_of(monkeypatch, trace, TS, "x", tmp_path / "three.png")
    assert len(fig.axes) == 3
    with Image.open(tmp_path / "three.png") as image:
        assert image.size == (720, 720)


def test_totals_over_parts_are_the_whole_traces_report():
    trace = drive.drive_trace(drive_series(), 4_000_000)
    whole = drive.drive_report(trace, TS, current_limit=3.0)
    totals = drive.DriveTotals(TS, 3.0)
    for rows in ([0], [], [1, 2], [3]):    # an empty part adds nothing
        totals.add(drive.DriveTrace(trace.t[rows], trace.motors, {q: v[rows] for q, v in trace.values.items()}))
    parts = totals.report()
    assert parts.pop("steps") == 4 and parts.pop("motors") == ["m1", "m2"]
    for key, value in parts.items():
        assert value == pytest.approx(whole[key], rel=1e-12), key
    # The part that holds a peak sets it, wherever it comes: the voltage's −30 V is in the second part.
    assert parts["peak_voltage_V"] == [30.0, 2.0] and parts["tracking_error_max_A"] == pytest.approx([0.5, 0.1])
    assert parts["energy_regenerated_J"] == pytest.approx([0.003, 0.001])
