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
