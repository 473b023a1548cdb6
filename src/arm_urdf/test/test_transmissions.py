"""arm_urdf.transmissions: the actuators of both transmission forms, our namespace's motor and spring inside them,
and every refusal as its one line."""
import math
import xml.etree.ElementTree as ET

import pytest

from arm_urdf import description as d
from arm_urdf import transmissions
from arm_urdf.description import UrdfError, parse
from urdf_samples import MIXED, joint, links, one_joint, robot, transmission


def refusal(text, **kwargs) -> str:
    with pytest.raises(UrdfError) as caught:
        parse(text, path="arm.urdf", **kwargs)
    message = str(caught.value)
    assert "\n" not in message and message.startswith("arm.urdf: ")
    return message


def test_both_transmission_forms_and_our_namespace():
    m1, m2, m4 = parse(MIXED).actuators
    assert (m1.name, m1.joint, m1.reduction, m1.transmission, m1.elastic) == ("m1", "j1", 50.0, "t1", None)
    assert m1.motor == d.Motor(0.05, 1.0, 2e-3, 2e-5, 1e-5, 20.0)
    assert (m2.name, m2.joint, m2.reduction, m2.transmission) == ("m2", "j2", 80.0, "t2")
    assert m2.motor == d.Motor(0.04, 1.0, 2e-3, 1e-5, 2e-6, 15.0) and m2.elastic == d.Elastic(300.0, 2.0)
    assert (m4.joint, m4.reduction, m4.elastic) == ("j4", 10.0, d.Elastic(50.0, 0.1))
    desc = parse(MIXED)
    assert desc.actuator_of("j2") is m2 or desc.actuator_of("j2") == m2
    assert desc.actuator_of("j3") is None


def test_an_actuator_without_our_namespace_is_an_ideal_motor_and_the_reduction_defaults_to_one():
    text = robot(links("a", "b") + joint("j", "a", "b") + '<transmission name="t"><joint name="j"/>'
                 '<actuator name="m"/></transmission>')
    (actuator,) = parse(text).actuators
    assert actuator.reduction == 1.0 and actuator.elastic is None
    assert actuator.motor == d.ideal_motor() == d.Motor(1.0, 1.0, 2e-3, 0.0, 0.0, math.inf)


def test_the_reduction_may_sit_in_the_joint_or_the_actuator_in_either_spelling():
    for where in ("joint", "actuator"):
        for tag in ("mechanicalReduction", "mechanical_reduction"):
            inner = f"<{tag}> 25 </{tag}>"
            j = f'<joint name="j">{inner}</joint>' if where == "joint" else '<joint name="j"/>'
            a = f'<actuator name="m">{inner}</actuator>' if where == "actuator" else '<actuator name="m"/>'
            text = robot(links("a", "b") + joint("j", "a", "b") + f'<transmission name="t">{j}{a}</transmission>')
            assert parse(text).actuators[0].reduction == 25.0


def test_the_transmission_type_may_be_an_attribute_and_any_simple_transmission():
    body = links("a", "b") + joint("j", "a", "b")
    text = robot(body + '<transmission name="t" type="pr2_mechanism_model/SimpleTransmission"><joint name="j"/>'
                 '<actuator name="m"/></transmission>')
    assert parse(text).actuators[0].name == "m"
    message = refusal(robot(body + '<transmission name="t"><type>transmission_interface/DifferentialTransmission'
                                   '</type><joint name="j"/><actuator name="m"/></transmission>'))
    assert message == ("arm.urdf: transmission 't' type: 'transmission_interface/DifferentialTransmission' is not "
                       "modelled (allowed: a SimpleTransmission)")
    assert "type: 'FourBarLinkage' is not modelled" in refusal(robot(
        body + '<transmission name="t" type="FourBarLinkage"><joint name="j"/><actuator name="m"/></transmission>'))
    assert "type: 'transmission_interface/FourBarLinkageTransmission' is not modelled" in refusal(robot(
        body + '<ros2_control name="r" type="system"><transmission name="t"><plugin>transmission_interface/'
               'FourBarLinkageTransmission</plugin><joint name="j"/><actuator name="m"/></transmission>'
               '</ros2_control>'))


def test_a_transmission_naming_a_missing_joint():
    assert refusal(robot(links("a", "b") + joint("j", "a", "b") + transmission("k", "m"))) == \
        "arm.urdf: transmission 't_k' <joint name>: no joint 'k' (allowed: the name of a <joint> of the file)"


def test_an_elastic_actuator_cannot_share_a_joints_name():
    body = links("a", "b") + joint("j", "a", "b")
    spring = '<arm:motor torque_constant="1" rotor_inertia="1e-4"/><arm:elastic stiffness="10"/>'
    assert refusal(robot(body + transmission("j", "j", spring))) == (
        "arm.urdf: actuator 'j': an elastic actuator named like a joint (its rotor is published under the actuator's "
        "name) (allowed: an actuator name no joint has)")
    assert parse(robot(body + transmission("j", "j"))).actuators[0].name == "j"   # a rigid one publishes no rotor


@pytest.mark.parametrize("inner, message", [
    ("<joint name='j'/><joint name='k'/><actuator name='m'/>",
     "transmission 't': 2 joints and 1 actuators (allowed: one <joint> and one <actuator> (a SimpleTransmission))"),
    ("<joint name='j'/>", "transmission 't': 1 joints and 0 actuators"),
    ("<joint/><actuator name='m'/>", "transmission 't' <joint name>: missing (allowed: a name on the transmission's "
                                     "<joint> and <actuator>)"),
    ("<joint name='j'/><actuator/>", "transmission 't' <actuator name>: missing"),
    ("<joint name='j'><mechanicalReduction>0</mechanicalReduction></joint><actuator name='m'/>",
     "transmission 't' <actuator 'm'> <mechanicalReduction>: '0' is out of range (allowed: a finite number > 0)"),
    ("<joint name='j'/><actuator name='m'><mechanical_reduction>-5</mechanical_reduction></actuator>",
     "<mechanical_reduction>: '-5' is out of range"),
    ("<joint name='j'><mechanicalReduction>2</mechanicalReduction></joint>"
     "<actuator name='m'><mechanicalReduction>2</mechanicalReduction></actuator>",
     "transmission 't' <actuator 'm'> reduction: given 2 times (allowed: one mechanical reduction)"),
    ("<joint name='j'/><actuator name='m'><mechanicalReduction/></actuator>",
     "<mechanicalReduction>: '' is not a number"),
])
def test_malformed_transmissions(inner, message):
    assert message in refusal(robot(links("a", "b") + joint("j", "a", "b") + f"<transmission name='t'>{inner}"
                                                                              "</transmission>"))


def test_a_transmission_without_a_name_is_named_by_its_place():
    text = robot(links("a", "b") + joint("j", "a", "b") + "<transmission><joint name='zz'/><actuator name='m'/>"
                                                         "</transmission>")
    assert "transmission '#0' <joint name>: no joint 'zz'" in refusal(text)
    assert parse(robot(links("a", "b") + joint("j", "a", "b") +
                       "<transmission><joint name='j'/><actuator name='m'/></transmission>")).actuators[0] \
        .transmission == "#0"


def test_the_robot_level_transmissions_come_before_the_ros2_control_ones():
    text = robot(links("a", "b", "c") + joint("j", "a", "b") + joint("k", "b", "c")
                 + '<ros2_control name="r" type="system"><transmission name="first"><joint name="j"/>'
                   '<actuator name="mj"/></transmission></ros2_control>'
                 + '<transmission name="second"><joint name="k"/><actuator name="mk"/></transmission>')
    assert [(a.transmission, a.name) for a in parse(text).actuators] == [("second", "mk"), ("first", "mj")]


def test_actuators_reads_an_element_tree_against_the_joints_given():
    root = ET.fromstring(robot(links("a", "b") + joint("j", "a", "b") + transmission("j", "m", reduction=" 7 ")))
    (j,) = parse(robot(links("a", "b") + joint("j", "a", "b"))).joints
    (m,) = transmissions.actuators(root, (j,), "x.urdf")
    assert (m.name, m.joint, m.reduction, m.transmission) == ("m", "j", 7.0, "t_j")
    with pytest.raises(UrdfError, match="^x.urdf: transmission 't_j' <joint name>: no joint 'j' "):
        transmissions.actuators(root, (), "x.urdf")
    assert transmissions.actuators(ET.fromstring("<robot/>"), (j,), None) == ()


def test_a_type_is_read_without_its_surrounding_whitespace():
    body = links("a", "b") + joint("j", "a", "b")
    text = robot(body + '<transmission name="t"><type>\n  transmission_interface/SimpleTransmission  \n</type>'
                        '<joint name="j"/><actuator name="m"/></transmission>')
    assert parse(text).actuators[0].name == "m"
    assert "transmission 't' type: 'SimpleTransmissionX' is not modelled" in refusal(robot(
        body + '<transmission name="t"><type> SimpleTransmissionX </type><joint name="j"/><actuator name="m"/>'
               '</transmission>'))
    assert "type: 'Other' is not modelled" in refusal(robot(
        body + '<transmission name="t"><plugin>Other</plugin><joint name="j"/><actuator name="m"/></transmission>'))


def test_the_type_element_is_read_before_the_plugin_and_the_attribute():
    body = links("a", "b") + joint("j", "a", "b")
    assert "type: 'A' is not modelled" in refusal(robot(
        body + '<transmission name="t" type="SimpleTransmission"><type>A</type><plugin>SimpleTransmission</plugin>'
               '<joint name="j"/><actuator name="m"/></transmission>'))
    assert "type: 'B' is not modelled" in refusal(robot(
        body + '<transmission name="t" type="SimpleTransmission"><plugin>B</plugin><joint name="j"/>'
               '<actuator name="m"/></transmission>'))


def test_unnamed_transmissions_are_numbered_in_file_order():
    text = robot(links("a", "b", "c") + joint("j", "a", "b") + joint("k", "b", "c")
                 + "<transmission><joint name='j'/><actuator name='m'/></transmission>"
                 + "<transmission><joint name='zz'/><actuator name='n'/></transmission>")
    assert "transmission '#1' <joint name>: no joint 'zz'" in refusal(text)
    assert "transmission '#1': 0 joints and 1 actuators" in refusal(robot(
        links("a", "b") + joint("j", "a", "b") + "<transmission><joint name='j'/><actuator name='m'/></transmission>"
        "<transmission><actuator name='n'/></transmission>"))


def test_a_transmission_on_a_fixed_joint_or_twice_on_one_joint():
    body = links("a", "b") + joint("j", "a", "b", "fixed")
    assert refusal(robot(body + transmission("j", "m"))) == (
        "arm.urdf: transmission 't_j' <joint name>: joint 'j' is fixed (allowed: a revolute, continuous or prismatic "
        "joint)")
    body = links("a", "b") + joint("j", "a", "b")
    assert refusal(robot(body + transmission("j", "m") + transmission("j", "n"))) == (
        "arm.urdf: transmission 't_j' <joint name>: joint 'j' has a second transmission (allowed: one transmission "
        "per joint)")
    for kind in ("continuous", "prismatic"):
        assert parse(robot(links("a", "b") + joint("j", "a", "b", kind) + transmission("j", "m"))).actuators[0] \
            .joint == "j"


@pytest.mark.parametrize("inside, message", [
    ('<arm:motor torque_constant="x"/>', "transmission 't_j' <actuator 'm'> <arm:motor> torque_constant: 'x' is not a "
                                        "number (allowed: a finite number > 0 and <= 1000)"),
    ('<arm:motor/>', "<actuator 'm'> <arm:motor> torque_constant: missing"),
    ('<arm:motor torque_constant="1"/><arm:motor torque_constant="1"/>',
     "transmission 't_j' <actuator 'm'>: 2 <arm:motor> and 0 <arm:elastic> (allowed: at most one of each)"),
    ('<arm:motor torque_constant="1" rotor_inertia="1e-4"/><arm:elastic stiffness="1"/><arm:elastic stiffness="1"/>',
     "1 <arm:motor> and 2 <arm:elastic>"),
    ('<arm:elastic stiffness="100"/>', "transmission 't_j' <actuator 'm'> <arm:elastic>: a spring needs the rotor's "
                                       "inertia (allowed: <arm:motor rotor_inertia> > 0 beside <arm:elastic>)"),
    ('<arm:motor torque_constant="1" rotor_inertia="0"/><arm:elastic stiffness="100"/>',
     "<arm:elastic>: a spring needs the rotor's inertia"),
    ('<arm:motor torque_constant="1" rotor_inertia="1e-4"/><arm:elastic damping="1"/>',
     "transmission 't_j' <actuator 'm'> <arm:elastic> stiffness: missing"),
])
def test_our_namespace_in_an_actuator_refuses_what_it_does_not_define(inside, message):
    assert message in refusal(one_joint(inside))


def test_a_spring_with_the_least_rotor_inertia_is_read():
    (m,) = parse(one_joint('<arm:motor torque_constant="1" rotor_inertia="1e-12"/>'
                           '<arm:elastic stiffness="100" damping="0.5"/>')).actuators
    assert m.motor.rotor_inertia == 1e-12 and m.elastic == d.Elastic(100.0, 0.5)


def test_the_namespace_and_the_reduction_tags():
    assert transmissions.OURS == "{urn:arm-stack:urdf:1}"
    assert transmissions.REDUCTION_TAGS == ("mechanicalReduction", "mechanical_reduction")
