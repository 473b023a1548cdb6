"""rpp stack without ROS: the node classes in lockstep order against the offline twin, the plant adapter, the
stack's node list, and the report from synthetic arrays."""
import json
import math

import numpy as np
import pytest

from arm_analysis.rpp import report as rpp_report

from arm_common import scenarios, system
from arm_analysis.rpp.report import RppRecording, analyse, joint_step, markdown
from arm_common.motor_law import MotorLaw
from arm_common.parameters import ParameterError
from arm_control.rpp.controller import CONTROLLERS, DESIGN_MODEL, RppController, check_model
from arm_analysis.rpp.experiment import simulate_step
from arm_control.rpp.lqr import PUBLISHED_GAINS
from arm_analysis.step_metrics import step_metrics
from arm_motor_drive.driver import CurrentDriver, DriverConfig
from arm_models.rpp.model import JOINT_NAMES, RppParams
from arm_models.rpp.parameters import measured_entries, state_from_measurement
from arm_sim.rpp.plant import RppSimPlant

TS = 1e-3


def run_stack_classes(controller, duration, model=None, k_t=(1.0, 1.0, 1.0), **options):
    """The objects of rpp_controller, current_driver and sim, called in the order of one lockstep step."""
    law = RppController(controller, model, k_t=k_t, **options)
    plant = RppSimPlant(RppParams(model=law.model), k_t, TS)
    driver = CurrentDriver(DriverConfig(n_motors=3))
    reference = np.full(3, 10.0)
    n = int(round(duration / TS))
    x, current = plant.initial_state(), np.zeros(3)
    ys, us = [], []
    for _ in range(n + 1):
        position, velocity, effort = plant.measure(x, current)  # /joint_states
        ys.append(position[:3])
        us.append(effort[:3])
        x_seen = state_from_measurement(plant.entries, plant.joint_names, position, velocity, law.plant.n_states)
        command = driver.compose(MotorLaw(current=law.currents(reference, x_seen, TS)), None, TS)
        current = command.current_at(x, 0.0)
        x = plant.step(x, command)
    # The torque of the step ending at t_k+1 was held from t_k (what rpp_report reads).
    return np.array(ys), np.array(us[1:])


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_stack_classes_equal_the_offline_twin_bit_for_bit(controller):
    y, u = run_stack_classes(controller, 0.4)
    for j, joint in enumerate(JOINT_NAMES):
        _, y_twin, u_twin = simulate_step(joint, controller, 0.4, TS)
        assert np.array_equal(y[:, j], y_twin)
        assert np.array_equal(u[:, j], u_twin[:-1])


def test_motor_constant_scales_current_not_torque():
    y1, u1 = run_stack_classes("pid_parallel", 0.2)
    y2, u2 = run_stack_classes("pid_parallel", 0.2, k_t=(0.5, 2.0, 4.0))
    assert np.allclose(y1, y2, rtol=1e-12, atol=1e-12) and np.allclose(u1, u2, rtol=1e-12)
    law = RppController("lqr", k_t=(0.5, 2.0, 4.0))
    x = np.zeros(law.plant.n_states)
    assert law.currents(np.full(3, 10.0), x, TS) == pytest.approx(law.torques(np.full(3, 10.0), x, TS)
                                                                     / np.array([0.5, 2.0, 4.0]))


def test_effort_limit_clips_every_controller():
    for controller in ("pid_parallel", "lqr"):
        _, u = run_stack_classes(controller, 0.2, effort_limit=0.05)
        assert np.max(np.abs(u)) == pytest.approx(0.05)


@pytest.mark.parametrize("model, names", [
    ("transfer_function", ("joint1", "joint2", "joint3")),
    ("printed_state_space", ("joint1", "joint2", "joint3", "joint1_aux", "joint3_aux")),
])
def test_joint_states_carry_the_whole_state(model, names):
    plant = RppSimPlant(RppParams(model=model), (1.0, 2.0, 3.0), TS)
    assert plant.joint_names == names and not plant.supports_policy
    x = np.random.default_rng(1).normal(size=plant.model.n_states)
    position, velocity, effort = plant.measure(x, np.array([1.0, 1.0, 1.0]))
    assert effort[:3].tolist() == [1.0, 2.0, 3.0] and np.all(np.isnan(effort[3:]))
    # Any order of the entries (by name), as a JointState may list them.
    order = np.arange(len(names))[::-1]
    back = state_from_measurement(measured_entries(plant.model), [names[i] for i in order], position[order],
                                  velocity[order], plant.model.n_states)
    assert np.array_equal(back, x)


def test_aux_entries_are_a_position_and_its_velocity():
    """ẋ3 = x4 in the printed joint 1 and 3 models: the aux entry is a (position, velocity) pair like a joint's."""
    plant = RppSimPlant(RppParams(model="printed_state_space"), (1.0, 1.0, 1.0), TS)
    for _, p, v in plant.entries:
        e = np.zeros(plant.model.n_states)
        e[v] = 1.0
        assert plant.model.derivative(e, np.zeros(3))[p] == 1.0


def test_lqr_needs_the_printed_models():
    with pytest.raises(ParameterError, match="'model'"):
        check_model("lqr", "transfer_function")
    with pytest.raises(ParameterError, match="'controller'"):
        check_model("fuzzy", "transfer_function")
    check_model("pid_parallel", "printed_state_space")  # a PID reads the position only: allowed
    assert DESIGN_MODEL["lqr"] == "printed_state_space" and DESIGN_MODEL["pid_parallel"] == "transfer_function"


def test_lqr_gain_sets():
    # Designed from the reproducing weights, the node's k is the paper's (section 3.2, 4 decimals) to its rounding.
    designed = RppController("lqr", lqr_gains="reproducing_weights").design()["joints"]
    assert np.allclose(designed["joint3"]["k"], (-8.6145, -12.4583, -18.4413, -28.5162), rtol=0, atol=5e-5)
    assert designed["joint2"]["k"][0] == pytest.approx(-0.0141, abs=5e-5)
    assert designed["joint3"]["k"] != list(PUBLISHED_GAINS["joint3"])   # designed, not the constant
    printed = RppController("lqr", lqr_gains="printed_weights").design()["joints"]
    assert printed["joint1"]["k"][0] == pytest.approx(-0.1, rel=1e-6)  # −√(1/100): 10 × the published k₁


# --- the stack's nodes ------------------------------------------------------------------------------------------

def settings(**overrides):
    return scenarios.load("rpp-step").with_overrides(overrides).settings


def test_rpp_nodes_wire_the_generic_driver_in_zoh():
    nodes = {n.name: n for n in system.resolve("rpp", settings(controller="lqr"))}
    assert list(nodes) == ["rpp_reference", "rpp_controller", "current_driver", "sim"]
    sim, driver = nodes["sim"].params, nodes["current_driver"].params
    assert sim["system"] == "rpp" and sim["command"] == "zoh" and driver["command"] == "zoh"
    assert sim["model"] == nodes["rpp_controller"].params["model"] == "printed_state_space"
    assert driver["motors"] == "motor1,motor2,motor3" and driver["use_feedforward"] is False
    assert sim["wait_for_nodes"] == "rpp_reference,rpp_controller,current_driver,recorder"
    assert nodes["rpp_reference"].params == {"step": 10.0, "Ts": 0.001}
    pid = {n.name: n for n in system.resolve("rpp", settings(controller="pid_interactive"))}
    assert pid["sim"].params["model"] == "transfer_function"


def test_rpp_nodes_reject_bad_settings():
    with pytest.raises(ParameterError, match="'model'"):
        system.resolve("rpp", settings(controller="lqr", model="transfer_function"))
    with pytest.raises(ParameterError, match="'controller'"):
        system.resolve("rpp", settings(controller="pid"))
    with pytest.raises(ParameterError, match="'gains'"):  # flex2's, not a parameter of any rpp node
        system.resolve("rpp", settings(gains="lqr"))
    assert {n.name: n for n in system.resolve("rpp", settings(watchdog_s=5.0))}["current_driver"].params[
        "watchdog_s"] == 5.0
    with pytest.raises(ParameterError, match="'derivative_filter_n'"):
        system.resolve("rpp", settings(derivative_filter_n=0.0))


def test_default_duration_holds_every_finite_settling_time():
    """15 s: every joint × controller settles (2 %) within the run but LQR joint 1 (its pole is −3.5e-5 1/s)."""
    duration, ts = settings()["duration"], settings()["Ts"]
    for joint in JOINT_NAMES:
        for controller in ("pid_parallel", "pid_interactive", "lqr"):
            t, y, u = simulate_step(joint, controller, duration, ts)
            settled = step_metrics(t, y, target=10.0).settling_time
            if (joint, controller) == ("joint1", "lqr"):
                assert math.isnan(settled)
            else:
                assert settled < duration - 5.0


# --- the report from arrays -------------------------------------------------------------------------------------

def recording(controller="pid_parallel", duration=3.0, dt=1e-3, design=None):
    """A recording as load_recording returns it, from the offline twin (u's last row NaN: after the run)."""
    ys, us = [], []
    for joint in JOINT_NAMES:
        t, y, u = simulate_step(joint, controller, duration, dt)
        ys.append(y)
        us.append(np.append(u[:-1], np.nan))
    if design is None:
        design = {**RppController(controller).design(), "command": "zoh"}
    return RppRecording(t, np.column_stack(ys), np.full((len(t), 3), 10.0), np.column_stack(us),
                        {"scenario": "rpp-step", "settings": {"controller": controller, "step": 10.0},
                         "window": [0.0, math.inf]}, design, [], False, "")


def test_joint_step_against_known_arrays():
    t = np.arange(0.0, 10.0 + 1e-9, 1e-2)
    tau = 0.5
    y = 4.0 * (1 - np.exp(-t / tau))
    u = np.append(np.where(t[:-1] < 1.0, 3.0, -1.0), np.nan)
    m = joint_step(t, y, u, target=4.0)
    assert m["overshoot_pct"] == 0.0
    assert m["rise_s"] == pytest.approx(tau * math.log(9), abs=1e-3)
    assert m["settling_s"] == pytest.approx(tau * math.log(50), abs=1e-3)
    assert m["peak_effort"] == 3.0 and m["max_effort_change"] == 4.0  # from 0 to 3, then 3 → −1
    assert m["rms_effort"] == pytest.approx(math.sqrt((9.0 * 1.0 + 1.0 * 9.0) / 10.0), rel=1e-9)


def test_report_of_the_twin_is_the_twins_metrics():
    rec = recording("pid_interactive")
    report = analyse(rec)
    for k, joint in enumerate(JOINT_NAMES):
        m = step_metrics(rec.t, rec.y[:, k], target=10.0)
        got = report["step"][joint]
        assert (got["overshoot_pct"], got["rise_s"], got["settling_s"]) == \
            (m.overshoot_pct, m.rise_time, m.settling_time)
        assert got["peak_effort"] == np.max(np.abs(rec.u[:-1, k]))
    assert report["controller"] == "pid_interactive" and report["claims"] == []
    assert report["gains"]["joint2"]["K"] == 30.0 and report["gains"]["joint2"]["ki"] == pytest.approx(1 / 6.0)


def test_report_states_the_claims_and_where_they_disagree():
    report = analyse(recording("pid_parallel"))
    verdicts = {c["joint"]: c["agrees"] for c in report["claims"]}
    over = {j: report["step"][j]["overshoot_pct"] for j in JOINT_NAMES}
    # The thresholds are the report's (no overshoot ≤ 0.5 %, small ≤ 10 %), not fitted to these numbers.
    assert verdicts == {"joint1": 0.5 < over["joint1"] <= 10, "joint2": over["joint2"] <= 0.5,
                        "joint3": 0.5 < over["joint3"] <= 10}
    text = markdown(report)
    for joint, agrees in verdicts.items():
        if not agrees:
            assert f"on {joint} gives" in text and "disagrees with the paper" in text


def test_lqr_report_json_is_strict_and_names_the_gains(tmp_path):
    design = {**RppController("lqr", lqr_gains="reproducing_weights").design(), "command": "zoh"}
    report = analyse(recording("lqr", duration=1.0, design=design))
    # The report names the gains of the run's design record (here designed, so unlike the printed constants).
    assert report["gains"] == {j: design["joints"][j]["k"] for j in JOINT_NAMES}
    assert report["gains"]["joint1"] != list(PUBLISHED_GAINS["joint1"])
    assert report["lqr_reproduction"]["joint2"]["reproducing_weights"]["R"] == 1e4
    text = json.dumps(rpp_report._jsonable(report), allow_nan=False)  # NaN (not reached) → null
    back = json.loads(text)
    assert back["step"]["joint1"]["rise_s"] is None
    assert set(back["step"]["joint3"]) >= {"overshoot_pct", "rise_s", "settling_s", "peak_effort"}
    md = markdown(report)
    assert "τ ln 50" in md and "R = 10⁴" in md


def test_dominant_pole_only_when_real_and_separated():
    assert rpp_report.dominant_real_pole([[-100.0, 0.0], [-1.3, 0.0], [-3.5e-5, 0.0]]) == -3.5e-5
    assert rpp_report.dominant_real_pole([[-0.45, 0.38], [-0.45, -0.38]]) is None
    assert rpp_report.dominant_real_pole([[-1.0, 0.0], [-2.0, 0.0]]) is None


def test_sweep_runs_and_summary(tmp_path):
    runs = rpp_report.SWEEP.runs({"duration": 3.0})
    assert [r.overrides["controller"] for r in runs] == ["pid_parallel", "pid_interactive", "lqr"]
    assert all(r.scenario == "rpp-step" and r.overrides["duration"] == 3.0 for r in runs)
    with pytest.raises(ValueError):
        rpp_report.SWEEP.runs({"controller": "lqr"})
    reports = {c: json.loads(json.dumps(rpp_report._jsonable(analyse(recording(c))))) for c in
               ("pid_parallel", "pid_interactive", "lqr")}
    text = rpp_report.SWEEP.summarize(reports, {}, tmp_path)  # no recordings there: said, not plotted
    assert "LQR: smoothest torques, joint1 | peak abs u 0.1 against" in text
    assert "not plotted" in text and text.count("| LQR |") == 3
