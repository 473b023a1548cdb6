"""What the generic nodes need of an arm (arm_control.control_design): the `system` parameter, the arm's design
found through the registry, and the schema of each node."""
import pytest
from rclpy.parameter import Parameter

from arm_common import system
from arm_common.parameters import Param
from arm_control import control_design
from arm_control.control_design import ControlDesign, chosen_system, design_of, node_schema, system_parameter


def test_the_system_parameter_chooses_among_the_registered_arms_flex2_by_default():
    p = system_parameter()
    assert (p.name, p.type, p.default) == ("system", "str", "flex2") and control_design.DEFAULT_SYSTEM == "flex2"
    assert p.choices == system.names() and "flex2" in p.choices


def test_flex2s_design_is_found_through_its_system():
    from arm_flex2.control import CONTROL
    assert design_of("flex2") is CONTROL


def test_an_arm_without_a_design_and_an_unknown_arm_are_refused_by_name():
    with pytest.raises(LookupError) as err:
        design_of("flex1")
    assert str(err.value) == "system 'flex1' has no control design for arm_control's nodes"
    with pytest.raises(system.UnknownSystem, match="'no_such_arm'"):
        design_of("no_such_arm")


@pytest.mark.parametrize("node", ["reference", "feedback", "feedforward"])
def test_a_nodes_schema_is_the_system_parameter_then_the_designs_own(node):
    from arm_flex2.control import CONTROL
    schema = node_schema("flex2", node)
    assert schema[0] == system_parameter() and schema[1:] == getattr(CONTROL, f"{node}_parameters")


def test_the_chosen_system_is_the_override_given_else_flex2():
    assert chosen_system({}) == "flex2"
    assert chosen_system({"system": Parameter("system", value="rpp"), "Ts": Parameter("Ts", value=0.01)}) == "rpp"


def test_a_design_without_a_live_rule_lets_every_live_change_run():
    design = ControlDesign((), (), (), names=lambda cfg: ((), ()), reference=lambda cfg, t: ((), ()),
                           feedback=lambda cfg: (None, {}), feedforward=lambda cfg: None)
    assert design.check_feedback_change({"k": 1.0}, {"k": 2.0}) is None
    assert ControlDesign.__dataclass_fields__["check_feedback_change"].default is control_design._no_live_rule
    assert isinstance(system_parameter(), Param)
