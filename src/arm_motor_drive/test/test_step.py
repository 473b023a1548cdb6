"""One current-driver step (arm_motor_drive.step): the law, then the electrical drive; without ROS."""
import math

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_common.parameters import validate
from arm_motor_drive.electrical import PERIOD_QUANTITIES, drive_from_config
from arm_motor_drive.parameters import DRIVER_PARAMETERS
from arm_motor_drive.step import DriverStep, drive_names


def config(**values):
    return validate(DRIVER_PARAMETERS, {"command": "zoh", **values})


def currents(*values):
    return MotorLaw(current=np.array(values, dtype=float))


def test_ideal_the_composed_law_reaches_the_motors_unchanged():
    step = DriverStep.from_config(config(current_limit=5.0))
    law, drive_values = step.compose(currents(1.0, 7.0), np.array([0.5, 0.5]), omega=None)
    assert drive_values is None
    assert np.array_equal(law.current, [1.5, 5.0]) and law.current_limit == 5.0
    assert step.steps == 1 and step.counters["saturated"] == 1


def test_electrical_the_motors_get_the_armature_mean_current_of_the_same_drive():
    c = config(mode="electrical")
    step, reference = DriverStep.from_config(c), drive_from_config(c)
    omega = np.array([3.0, -2.0])
    for i_ref in ([10.0, -4.0], [12.0, 0.0]):
        law, values = step.compose(currents(*i_ref), None, omega)
        expected = reference.run(np.array(i_ref), omega)
        assert np.array_equal(law.current, expected.i_mean)
        assert np.array_equal(values, np.concatenate([getattr(expected, q) for q in PERIOD_QUANTITIES]))
    assert len(values) == len(drive_names(("motor1", "motor2"))) == 2 * len(PERIOD_QUANTITIES)


def test_electrical_a_held_reference_is_reached_by_the_current_loop():
    """The PI loop is designed for i/i* = ω_c/(s + ω_c), 1 kHz (τ = 0.16 ms): after five 1 ms periods the
    armature's mean current sits on a constant reference, back-EMF compensated, up to the sampled loop's
    small overshoot (0.1 %)."""
    step = DriverStep.from_config(config(mode="electrical"))
    for _ in range(5):
        law, values = step.compose(currents(10.0, -6.0), None, np.array([20.0, -10.0]))
    assert np.allclose(law.current, [10.0, -6.0], rtol=1e-3)
    assert step.counters["voltage_saturated_steps"] == 0


def test_a_supply_too_low_for_the_step_is_counted_as_voltage_saturated():
    step = DriverStep.from_config(config(mode="electrical", V_s=1.0))
    law, values = step.compose(currents(50.0, 0.0), None, np.zeros(2))
    assert step.counters["voltage_saturated_steps"] == 1 and law.current[0] < 1.0   # at most V_s/R_a = 1 A


def test_the_safe_command_is_counted_and_is_not_a_law_step():
    step = DriverStep.from_config(config(watchdog_command="zero"))
    step.compose(currents(3.0, 4.0), None, None)
    law, _ = step.safe("zero", None)
    assert np.array_equal(law.current, [0.0, 0.0])
    assert np.array_equal(step.safe("hold", None)[0].current, [3.0, 4.0])
    assert step.counters["watchdog"] == 2 and step.steps == 1


def test_an_electrical_drive_needs_the_sampled_command_mode():
    with pytest.raises(ValueError, match="parameter 'mode' = 'electrical' is invalid with command='policy'"):
        DriverStep.from_config(config(mode="electrical", command="policy"))


def test_a_malformed_input_stands_for_nan_which_the_law_rejects():
    step = DriverStep.from_config(config(on_reject="zero"))
    law, _ = step.compose(step.malformed_input("feedback"), step.malformed_input("feedforward"), None)
    assert np.array_equal(law.current, [0.0, 0.0]) and step.counters["rejected"] == 1
    assert all(math.isnan(v) for v in step.malformed_input("feedforward"))


def test_diagnostics_are_due_on_each_new_rejection_and_every_n_steps():
    step = DriverStep.from_config(config())
    due = []
    for k, value in enumerate([1.0, 1.0, math.nan, 1.0, 1.0, 1.0]):
        step.compose(currents(value, 0.0), None, None)
        due.append(step.report_due(every=3))
    assert due[0] is None and due[1] is None
    assert due[2][0] and "non-finite" in due[2][1]          # the rejection, at once (step 3 too: it wins)
    assert due[3] is None and due[4] is None
    assert due[5] == (False, "ok")                           # step 6


def test_the_inputs_besides_the_state_and_their_topics():
    from arm_motor_drive.step import INPUT_TOPICS
    assert INPUT_TOPICS == {"feedback": "/arm/current/feedback", "feedforward": "/arm/current/feedforward"}


def test_the_drive_entries_are_each_quantity_motor_by_motor():
    assert drive_names(("a", "b")) == [f"{q}/{m}" for q in PERIOD_QUANTITIES for m in ("a", "b")]
    assert drive_names(("a", "b"))[:3] == ["i_ref/a", "i_ref/b", "i_mean/a"]


def test_an_electrical_step_keeps_the_laws_limit_and_an_unread_velocity_is_zero():
    c = config(mode="electrical", current_limit=12.0)
    step, reference = DriverStep.from_config(c), drive_from_config(c)
    law, _ = step.compose(currents(10.0, -4.0), None, omega=None)
    assert law.current_limit == 12.0 and law.gain is None
    assert np.array_equal(law.current, reference.run(np.array([10.0, -4.0]), np.zeros(2)).i_mean)
    assert step.n_motors == 2 and step.Ts == 1e-3 and step.drive is not None


def test_an_ideal_step_has_no_drive_and_no_drive_values():
    step = DriverStep.from_config(config())
    assert step.drive is None and step.counters is step.driver.counters
    law, values = step.safe("zero", None)
    assert values is None and law.current.tolist() == [0.0, 0.0] and step.steps == 0


def test_the_ideal_drive_takes_either_command_and_the_refusal_says_why():
    assert DriverStep.from_config(config(command="policy")).drive is None
    with pytest.raises(ValueError) as err:
        DriverStep.from_config(config(mode="switching", command="policy"))
    assert str(err.value) == ("parameter 'mode' = 'switching' is invalid with command='policy': allowed 'ideal' "
                              "(the electrical drive samples at the PWM rate; a policy law is executed continuously "
                              "by the simulator)")


def test_a_step_knows_which_joint_turns_each_motor_and_through_which_reduction():
    step = DriverStep.from_config(config(motors="m1,m2", motor_joints="link1,rotor2", reductions=[100.0, 1.0]))
    assert step.speeds.joints == ("link1", "rotor2") and step.speeds.reductions.tolist() == [100.0, 1.0]


def test_electrical_each_motor_gets_its_own_armature_and_limit():
    """Motor a: 1 Ω behind a 2 V supply, at most V_s/R_a = 2 A however much is asked; motor b: 0.5 Ω, its own
    limit of 3 A (1.5 V: within the supply). What is left of each transient decays with the armature's
    τ = L_a/R_a (2 and 4 ms): 50 ms is 12 τ or more."""
    c = config(mode="electrical", motors="a,b", V_s=2.0, motor_R_a=[1.0, 0.5], motor_current_limit=[100.0, 3.0])
    step = DriverStep.from_config(c)
    for _ in range(50):
        law, values = step.compose(currents(5.0, 5.0), None, np.zeros(2))
    assert law.current[0] == pytest.approx(2.0, rel=1e-5) and law.current[1] == pytest.approx(3.0, rel=1e-4)
    assert values[:2].tolist() == [5.0, 3.0]          # i_ref: the driver's own limit acts before the drive
    assert step.counters["saturated"] == 50 and step.counters["voltage_saturated_steps"] == 50
