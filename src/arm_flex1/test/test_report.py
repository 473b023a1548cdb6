"""flex1's report reads a recording as the stack writes it: the twin's run written to an MCAP bag here, read back
through arm_analysis.load(), gives the step metrics of the twin's own arrays."""
import math

import numpy as np
import pytest

pytest.importorskip("mcap")
pytest.importorskip("rosbags.typesys")

from arm_analysis import load, report_writer  # noqa: E402
from arm_analysis.step_metrics import held_rms, step_metrics  # noqa: E402
from arm_common.cdr import encode_joint_state  # noqa: E402
from arm_flex1 import report  # noqa: E402
from arm_flex1.controller import controller_from_config  # noqa: E402
from arm_flex1.model import JOINT_NAMES, MOTOR_NAMES  # noqa: E402
from arm_flex1.plant import plant_from_config  # noqa: E402
from arm_flex1.system import SYSTEM  # noqa: E402
from known_bags import open_bag, write_run  # noqa: E402

SETTINGS = {"setpoint": 0.8, "duration": 1.0}
TOPICS = {"/joint_states": "sensor_msgs/msg/JointState", "/arm/motor_current": "sensor_msgs/msg/JointState",
          "/arm/controller_design": "std_msgs/msg/String"}


def write_twin_bag(bag_dir):
    """The twin's states and currents as the sim and the driver publish them; the driver also answers the last state
    (never applied), and the sim re-sends state 10 (a copy)."""
    nodes = SYSTEM.resolve(SETTINGS)
    run = SYSTEM.load("twin")(nodes)
    cfg = {n.name: n.params for n in nodes}
    plant = plant_from_config(cfg["sim"])
    _, design = controller_from_config(cfg["flex1_controller"])
    writer = open_bag(bag_dir, TOPICS)
    write_run(writer, "flex1-step", "flex1", SETTINGS, cfg, design)
    currents = np.append(run.current[:, 0], design["i_star"])
    for k, x in enumerate(run.x):
        t_ns, log = int(round(run.t[k] * 1e9)), 10 + 3 * k
        position, velocity, effort = plant.measure(x, run.current[k - 1] if k else np.zeros(1))
        state = encode_joint_state(t_ns, JOINT_NAMES, position, velocity, effort)
        for copy in range(2 if k == 10 else 1):
            writer.write("/joint_states", state, log + copy, log + copy)
        writer.write("/arm/motor_current", encode_joint_state(t_ns, MOTOR_NAMES, effort=[currents[k]]), log + 2,
                     log + 2)
    writer.close()
    return run, design


def recording(t_ns, q, current=None, design=None, run_info=None, diagnostics=(), extra=None):
    """A Recording of flex1's topics made of known arrays (q: (n, 2) link and motor angles)."""
    from pathlib import Path
    from arm_analysis.recording import Recording
    raw = {"/joint_states": [encode_joint_state(int(t), JOINT_NAMES, qk, np.zeros(2), np.zeros(2))
                             for t, qk in zip(t_ns, q)]}
    types = {"/joint_states": "sensor_msgs/msg/JointState"}
    if current is not None:
        raw["/arm/motor_current"] = [encode_joint_state(int(t), MOTOR_NAMES, effort=[i]) for t, i in zip(t_ns, current)]
        types["/arm/motor_current"] = "sensor_msgs/msg/JointState"
    for topic, messages in (extra or {}).items():
        raw[topic], types[topic] = messages, "sensor_msgs/msg/JointState"
    return Recording(Path("/nowhere/run"), run_info=run_info or {}, design=design, diagnostics=list(diagnostics),
                     topic_types=types, raw=raw)


T_NS = np.arange(11) * 100_000_000                 # 0 … 1 s
LINK = np.array([0.0, 0.3, 0.6, 0.8, 0.9, 0.95, 0.98, 1.0, 1.0, 1.0, 1.0])
Q = np.column_stack([LINK, LINK + 0.05])
CURRENT = np.linspace(2.0, 0.5, 11)
DESIGN = {"controller": "lqr_gravity_ff", "setpoint": 1.0, "i_star": 0.5, "K": [1.23456, 2.0, 3.0, 4.0],
          "Q": [100.0, 1.0, 1.0, 0.01], "R": 1.0, "closed_loop_poles": [[-1.0, 2.0], [-3.5, 0.0]]}


def test_a_recording_is_read_as_the_link_the_motor_and_the_held_current():
    run = report.from_recording(recording(T_NS, Q, CURRENT, DESIGN))
    assert np.array_equal(run.t, T_NS / 1e9) and np.array_equal(run.q, Q) and np.array_equal(run.current, CURRENT)
    assert run.setpoint == 1.0
    missing = report.from_recording(recording(T_NS, Q, run_info={"nodes": {"flex1_controller": {"setpoint": 0.4}}}))
    assert missing.setpoint == 0.4 and np.isnan(missing.current).all()        # no current recorded, no design


def test_a_recording_without_states_or_a_set_point_is_refused():
    from arm_common.errors import RecordingUnreadable
    rec = recording(T_NS, Q)
    with pytest.raises(RecordingUnreadable, match=r"^/nowhere/run: no /arm/controller_design and no set point"):
        report.from_recording(rec)
    rec.raw.pop("/joint_states")
    with pytest.raises(RecordingUnreadable, match=r"^/nowhere/run: no /joint_states in the recording \(did the run "
                                                  r"start\? see its run/logs\)$"):
        report.from_recording(rec)


def test_the_step_response_is_read_over_the_window():
    diagnostics = [{"name": "sim", "message": "run complete", "values": {"steps": "10", "wall_s": "0.5",
                                                                         "steps_per_s": "20", "stale": "1",
                                                                         "retransmits": "2", "exit_code": "0"}},
                   {"name": "current_driver", "message": "", "values": {"rejected": "3", "saturated": "4"}}]
    rec = recording(T_NS, Q, CURRENT, DESIGN, {"scenario": "flex1-step", "window": [0.0, 0.8],
                                               "settings": {"Ts": 0.1}}, diagnostics)
    rep = report.report_of(rec)
    assert rep["window"] == [0.0, 0.8] and rep["samples"] == 9
    expected = step_metrics(T_NS[:9] / 1e9, LINK[:9], target=1.0)
    assert rep["step"]["overshoot_pct"] == expected.overshoot_pct and rep["step"]["rise_s"] == expected.rise_time
    assert rep["step"]["final_error_rad"] == LINK[8] - 1.0 and rep["step"]["i_star_a"] == 0.5
    assert rep["step"]["peak_current_a"] == 2.0 and rep["step"]["final_current_a"] == CURRENT[7]
    assert rep["step"]["rms_current_a"] == held_rms(T_NS[:9] / 1e9, CURRENT[:9])
    assert rep["peak_twist_rad"] == pytest.approx(0.05)
    assert (rep["steps"], rep["wall_s"], rep["steps_per_s"], rep["sim_exit_code"]) == (10, 0.5, 20.0, 0)
    assert rep["counts"] == {"rejected": 3, "saturated": 4, "stale": 1, "retransmits": 2}
    assert (rep["scenario"], rep["system"], rep["controller"], rep["sim_message"]) == (
        "flex1-step", "flex1", "lqr_gravity_ff", "run complete")
    assert rep["settings"] == {"Ts": 0.1} and rep["design"] == DESIGN and rep["truncated"] is False
    assert "realtime" not in rep
    whole = report.report_of(recording(T_NS, Q, CURRENT, DESIGN), window=(0.2, 5.0))
    assert whole["window"] == [0.2, 1.0] and whole["samples"] == 9 and whole["steps"] == 10
    assert math.isnan(whole["wall_s"]) and whole["sim_exit_code"] is None and whole["counts"]["rejected"] == 0


def test_a_window_of_fewer_than_two_states_is_refused_and_a_run_on_its_set_point_has_no_step():
    from arm_common.errors import ArmError
    with pytest.raises(ArmError, match=r"^/nowhere/run: fewer than two states in the window \[0\.5, 0\.5\] s$"):
        report.report_of(recording(T_NS, Q, CURRENT, DESIGN), window=(0.5, 0.5))
    resting = report.step_response(T_NS / 1e9, np.ones(11), CURRENT, 1.0, 0.5)
    assert all(math.isnan(resting[k]) for k in ("overshoot_pct", "rise_s", "settling_s"))
    assert resting["final_error_rad"] == 0.0 and resting["setpoint_rad"] == 1.0
    assert report.report_of(recording(T_NS, Q, CURRENT, {}, {"nodes": {"flex1_controller": {"setpoint": 1.0}}}))[
        "controller"] == "unknown"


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


def test_a_real_time_run_is_set_beside_its_lockstep_twin():
    from arm_analysis import loop_timing
    from arm_common.system import simulate
    settings = {"setpoint": 1.0, "duration": 0.5, "Ts": 0.01}
    twin = simulate("flex1", settings)
    t_ns = np.round(twin.t * 1e9).astype(np.int64)
    timing = [encode_joint_state(int(t), ("latency_s", "tick_late_s", "period_s", "held"),
                                 effort=[1e-4, 1e-5, 0.01, 0.0]) for t in t_ns]
    rec = recording(t_ns, twin.x[:, 0::2], np.append(twin.current[:, 0], np.nan), DESIGN,
                    {"settings": settings, "nodes": {"sim": {"Ts": 0.01}}}, extra={"/arm/loop_timing": timing})
    rep = report.report_of(rec)
    lock = rep["realtime"]["lockstep_step"]
    assert rep["realtime"]["timing"] == loop_timing.timing_report(loop_timing.loop_trace(rec.topic(
        "/arm/loop_timing")), 0.01, [])
    assert lock["overshoot_pct"] == rep["step"]["overshoot_pct"] and lock["rise_s"] == pytest.approx(
        rep["step"]["rise_s"], rel=1e-12)                  # the run is its twin: the same step
    assert lock["peak_current_a"] == rep["step"]["peak_current_a"]
    lines = report.markdown(rep).split("\n")
    twin_line = next(line for line in lines if line.startswith("The lockstep twin of the same settings"))
    assert twin_line == (f"The lockstep twin of the same settings: overshoot {lock['overshoot_pct']:.2f} %, rise "
                         f"{lock['rise_s']:.3f} s, settling {lock['settling_s']:.3f} s, final error "
                         f"{lock['final_error_rad']:.3e} rad, peak current {lock['peak_current_a']:.4g} A.")
    assert loop_timing.markdown(rep["realtime"]["timing"]) in "\n".join(lines)


def test_the_figure_is_the_angles_beside_the_set_point_and_the_held_current(tmp_path, monkeypatch):
    saved = []
    save = report_writer.save_figure
    monkeypatch.setattr(report.report_writer, "save_figure",
                        lambda fig, path, data=None: saved.append((path, fig)) or save(fig, path, data))
    run = report.from_recording(recording(T_NS, Q, CURRENT, DESIGN))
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
    for ax in (angles, current):
        assert ax.xaxis.get_gridlines()[0].get_visible() and ax.xaxis.get_gridlines()[0].get_alpha() == 0.3
