"""An arm from a URDF through every mode of the current driver (arm_urdf.system): the driver gets each motor's
armature, limit and shaft speed from the file, and the twin turns the motors as the driver node does.

flex2 written as a URDF, moving 0.5 and −0.3 rad in 0.1 s under pd_gravity (30 rad/s loops; its currents peak
at 563 A). Measured, on a supply that never saturates: with the current loop at 10 kHz (PWM 40 kHz) the held
currents differ from the ideal source's by 9.1e-5 of their peak (0.051 A), at 100 kHz (PWM 400 kHz) by 9.2e-6
(0.0052 A): the loop's lag, i/i* = ω_c/(s + ω_c), shrinks as 1/ω_c.
"""
import numpy as np
import pytest

from arm_common import system

pytest.importorskip("pinocchio")

FLEX2_MOVE = {"urdf": "flex2", "reference": "point", "q0": [0.0, 0.0], "set_point": [0.5, -0.3],
              "move_start": 0.0, "move_time": 0.1, "duration": 0.1, "gravity": [0.0, 0.0, -9.8],
              "controller": "pd_gravity", "bandwidth": [30.0, 30.0], "Ts": 0.001}
STIFF_SUPPLY = 1e6   # V: the loop never saturates, whatever its gain


def simulate(**settings):
    return system.get("urdf").simulate({**FLEX2_MOVE, **settings})


def nodes(**settings):
    return {n.name: n for n in system.get("urdf").resolve({**FLEX2_MOVE, **settings})}


def test_a_fast_current_loop_gives_the_ideal_sources_currents():
    ideal = simulate(mode="ideal").current
    peak = np.max(np.abs(ideal))
    gap = {}
    for bandwidth in (1e4, 1e5):
        run = simulate(mode="electrical", bandwidth_hz=bandwidth, pwm_hz=4 * bandwidth, V_s=STIFF_SUPPLY)
        gap[bandwidth] = np.max(np.abs(run.current - ideal)) / peak
    assert peak > 500.0 and gap[1e5] < 2e-5
    assert 5.0 < gap[1e4] / gap[1e5] < 20.0          # ten times the bandwidth, a tenth of the lag


def test_the_driver_gets_flex2s_motors_from_the_file():
    driver = nodes(mode="switching")["current_driver"].params
    assert driver["motors"] == "motor1,motor2" and driver["motor_joints"] == "motor1,motor2"
    assert driver["reductions"] == [1.0, 1.0] and driver["motor_k_b"] == [0.8, 0.8]     # k_t of the file
    assert driver["motor_R_a"] == [1.0, 1.0] and driver["motor_L_a"] == [0.002, 0.002]   # the schema's defaults
    assert driver["mode"] == "switching"


def limited_flex2(tmp_path):
    """flex2 with motor 1 limited to 15 A and motor 2 of 5 Ω (at most (V_s + k_b ω)/R_a from the supply)."""
    from arm_urdf.builtin import text
    first, second, third = text("flex2").split('<arm:motor torque_constant="0.8"')
    path = tmp_path / "flex2-limited.urdf"
    path.write_text(f'{first}<arm:motor torque_constant="0.8" current_limit="15"{second}'
                    f'<arm:motor torque_constant="0.8" resistance="5"{third}')
    return str(path)


@pytest.mark.parametrize("mode", ["electrical", "switching"])
def test_each_motor_meets_its_own_limit_and_its_own_supply_bound(tmp_path, mode):
    urdf = limited_flex2(tmp_path)
    ideal = simulate(urdf=urdf, mode="ideal")
    assert np.max(np.abs(ideal.current[:, 0])) == 15.0 and np.max(np.abs(ideal.current[:, 1])) > 40.0
    run = simulate(urdf=urdf, mode=mode, V_s=48.0)
    held = np.abs(run.current)
    assert 14.9 < np.max(held[:, 0]) <= 15.0 * (1 + 2e-4)        # the limit, up to the loop's overshoot
    emf = 0.8 * np.abs(run.x[:-1, 7])                            # motor 2's back-EMF over each step [V]
    assert np.all(held[:, 1] <= (48.0 + emf) / 5.0) and np.max(held[:, 1]) > 9.0


def test_the_twin_turns_each_motor_at_its_joints_velocity_through_its_reduction(tmp_path):
    """m1 rigid on j1 (N = 50), m2 and m4 elastic (N = 80, 10) on their rotors: ω = N v of that joint."""
    from arm_motor_drive.step import DriverStep
    from arm_urdf.system import motor_speeds
    from urdf_samples import MIXED
    path = tmp_path / "mixed.urdf"
    path.write_text(MIXED)
    spec = system.get("urdf").resolve({**FLEX2_MOVE, "urdf": str(path), "q0": [0.0] * 4, "set_point": [0.0] * 4,
                                        "bandwidth": [10.0] * 3, "mode": "electrical"})
    config = next(n.params for n in spec if n.name == "current_driver")
    joints = ("j1", "j2", "j3", "j4", "m2", "m4")
    velocity = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6]
    speeds = motor_speeds(DriverStep.from_config(config), joints)(velocity)
    assert speeds.tolist() == [50 * 0.1, 80 * -0.5, 10 * 0.6]
    assert motor_speeds(DriverStep.from_config({**config, "mode": "ideal"}), joints)(velocity) is None
