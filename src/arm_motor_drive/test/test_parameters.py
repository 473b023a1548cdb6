"""How the stacks configure the motor drive, before any process starts."""
import pytest

from arm_common.scenarios import load
from arm_common.system import resolve
from arm_common.parameters import ParameterError


def driver_of(system, scenario, **overrides):
    nodes = resolve(system, load(scenario).with_overrides(overrides).settings)
    return next(n.params for n in nodes if n.name == "current_driver")


def test_flex2_back_emf_constant_follows_the_plants_torque_constant():
    assert driver_of("flex2", "flex2-point", command="zoh", mode="electrical")["k_b"] == 0.8
    assert driver_of("flex2", "flex2-point", command="zoh", mode="electrical", k_t=0.5)["k_b"] == 0.5
    assert driver_of("flex2", "flex2-point", command="zoh", mode="electrical", k_b=0.3)["k_b"] == 0.3


def test_the_electrical_drive_is_refused_with_the_policy_command():
    with pytest.raises(ParameterError, match=r"'mode' = 'electrical' is invalid: allowed 'ideal' with command=policy"):
        resolve("flex2", load("flex2-point").with_overrides({"mode": "electrical"}).settings)


@pytest.mark.parametrize("system,scenario", [("rrr", "rrr-square"), ("rpp", "rpp-step")])
def test_rrr_and_rpp_take_their_currents_as_ideal(system, scenario):
    with pytest.raises(ParameterError, match=rf"'mode' = 'switching' is invalid: allowed 'ideal' for {system}"):
        resolve(system, load(scenario).with_overrides({"mode": "switching"}).settings)


def test_the_drives_settings_are_the_given_ones_over_the_defaults_and_k_b_is_the_motors_k_t():
    from arm_motor_drive.parameters import DRIVE_PARAMETER_NAMES, drive_settings
    assert DRIVE_PARAMETER_NAMES == ("mode", "R_a", "L_a", "k_b", "V_s", "pwm_hz", "bandwidth_hz")
    out = drive_settings({"mode": "electrical", "V_s": 48.0, "current_limit": 5.0}, motor_k_t=0.8)
    assert out == {"mode": "electrical", "R_a": 1.0, "L_a": 0.002, "k_b": 0.8, "V_s": 48.0, "pwm_hz": 20_000.0,
                   "bandwidth_hz": 1_000.0}
    assert drive_settings({"k_b": 0.3}, motor_k_t=0.8)["k_b"] == 0.3


def test_an_arm_without_an_electrical_model_takes_only_the_ideal_drive():
    from arm_motor_drive.parameters import require_ideal_drive
    require_ideal_drive("toy", {})
    require_ideal_drive("toy", {"mode": "ideal"})
    with pytest.raises(ParameterError) as err:
        require_ideal_drive("toy", {"mode": "electrical"})
    assert str(err.value) == ("parameter 'mode' = 'electrical' is invalid: allowed 'ideal' for toy (the electrical "
                              "drive is modelled for flex2 and arms from a URDF)")


def test_by_default_the_driver_serves_flex2_as_the_sim_does_and_its_live_limits_are_those_the_node_applies():
    from arm_common.parameters import validate
    from arm_motor_drive.parameters import DRIVER_PARAMETERS
    from arm_sim.parameters import sim_schema
    c = validate(DRIVER_PARAMETERS, {})
    sim = validate(sim_schema("flex2"), {})
    assert (c["joints"], c["motors"]) == ("link1,link2,motor1,motor2", "motor1,motor2")    # flex2's
    assert c["command"] == sim["command"] and c["Ts"] == sim["Ts"]
    assert c["reject_above"] == 1e9 and c["on_reject"] == "hold"                            # driver.py's contract
    # current_driver_node.apply_parameters reads exactly these at a step boundary
    assert {p.name for p in DRIVER_PARAMETERS if p.live} == {"current_limit", "slew_rate", "reject_above",
                                                               "watchdog_s"}


def test_the_schema_is_the_published_reference(published_rows):
    """docs/parameters.md (its "shared: current_driver" table, as arm_bringup.params_doc writes a schema) is what
    a user reads: every name, type, default, unit, bound, choice, liveness and description, in order."""
    from arm_bringup.params_doc import table
    from arm_motor_drive.parameters import DRIVER_PARAMETERS
    assert table(DRIVER_PARAMETERS)[2:] == published_rows("shared: current_driver")
