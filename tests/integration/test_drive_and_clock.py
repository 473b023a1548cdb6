"""The electrical drive and the real-time clock through the real stack, read back from the MCAP."""
import json

import numpy as np

from arm_flex2.analysis import load_recording
from arm_common.system import simulate
from arm_common.scenarios import load

from stack_helpers import arm, assert_refused_before_start, topic_counts

SAMPLED = {"command": "zoh", "gains": "dlqr", "variant": "physical", "feedforward": "physical"}


def sets(**settings):
    return [a for k, v in settings.items() for a in ("--set", f"{k}={v}")]


def test_electrical_drive_run_equals_its_twin_and_the_sim_applies_the_armature_current(bags):
    settings = {**SAMPLED, "controller": "pd_ff", "duration": 0.3, "mode": "electrical", "V_s": 60.0}
    arm("run", "flex2-point", *sets(**settings), "--no-plots", "--out", str(bags / "el"))
    rec = load_recording(bags / "el")
    twin = simulate("flex2", load("flex2-point").with_overrides(settings).settings)
    assert np.array_equal(rec.x, twin.x)
    drive = rec.drive.values
    assert rec.drive.motors == ["motor1", "motor2"] and len(rec.drive.t) == 300
    # What the sim applied over step k (the effort of state k+1, k_t·i) is the armature's mean current.
    assert np.allclose(rec.motor_torque[1:] / 0.8, drive["i_mean"], rtol=1e-12, atol=1e-12)
    assert np.array_equal(drive["i_mean"], twin.current)    # the twin holds the same currents
    report = json.loads((bags / "el" / "report.json").read_text())
    d = report["drive"]
    # 60 V cannot push the transient's ~100 A through 1 Ω: the loop saturates and lags its reference.
    assert min(d["voltage_saturated_s"]) > 0 and max(d["peak_voltage_V"]) <= 60.0 + 1e-9
    assert min(d["tracking_error_max_A"]) > 10.0
    # Beside the ideal current source (the twin of the same settings with mode=ideal): the lag costs error.
    ideal = d["ideal"]
    assert set(ideal) == {"e1", "e3", "e5", "e7"} and ideal["e1"]["rms_run"] != ideal["e1"]["rms_twin"]
    assert "time at the supply voltage" in (bags / "el" / "report.md").read_text()


def test_electrical_drive_needs_the_sampled_command_mode(bags):
    proc = arm("run", "flex2-point", "--set", "mode=electrical", "--set", "command=policy", "--out",
               str(bags / "refused"), check=False)
    assert_refused_before_start(proc, bags / "refused")
    assert "parameter 'mode' = 'electrical'" in proc.stderr and "command=zoh" in proc.stderr


def test_realtime_clock_records_and_reports_the_loop_timing(bags):
    settings = {**SAMPLED, "controller": "pd", "duration": 0.5, "Ts": 0.005, "clock": "realtime"}
    arm("run", "flex2-point", *sets(**settings), "--no-plots", "--out", str(bags / "rt"))
    report = json.loads((bags / "rt" / "report.json").read_text())
    rt = report["realtime"]
    steps = 100
    assert rt["steps"] == steps == report["steps"]
    assert sum(rt["counts"].values()) == steps          # every step's command: on time, late, too late or lost
    rec = load_recording(bags / "rt")
    assert len(rec.loop.t) == steps and int(np.sum(rec.loop.held)) == rt["held_steps"]
    assert rec.loop.held[0] == 0      # the wall clock starts once step 0 is answered: the loop is closed
    arrived = rec.loop.latency_s[np.isfinite(rec.loop.latency_s)]
    assert len(arrived) == steps - rt["held_steps"] and np.all(arrived > 0)
    assert set(rt["lockstep"]) == {"e1", "e3", "e5", "e7"}
    assert topic_counts(bags / "rt")["/arm/loop_timing"] == steps


def test_realtime_clock_on_an_rclpy_timer_and_a_thread_the_machine_refuses_a_cpu(bags):
    """Both clocks tick every step; a CPU the machine has not is said in the sim's log, and the run goes on."""
    settings = {**SAMPLED, "controller": "pd", "duration": 0.2, "Ts": 0.005, "clock": "realtime",
                "layout": "composed"}
    for name, clock in (("timer", {"realtime_thread": "false"}),
                        ("thread", {"realtime_thread": "true", "realtime_cpu": 1023, "realtime_gc": "disabled"})):
        arm("run", "flex2-point", *sets(**settings, **clock), "--no-plots", "--out", str(bags / name))
        report = json.loads((bags / name / "report.json").read_text())
        assert report["realtime"]["steps"] == 40 == topic_counts(bags / name)["/arm/loop_timing"]
    log = (bags / "thread" / "run" / "logs" / "composed.log").read_text()
    assert "CPU 1023 refused" in log and "any CPU" in log
    assert "refused" not in (bags / "timer" / "run" / "logs" / "composed.log").read_text()
