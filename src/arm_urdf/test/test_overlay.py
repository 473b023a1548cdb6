"""arm_urdf.overlay: transmissions appended to a URDF that has none, each one the reader reads back as it was
specified, the rest of the text left as it was."""
import xml.etree.ElementTree as ET

import pytest

from arm_urdf import overlay
from arm_urdf.description import parse
from urdf_samples import joint, links, robot


def test_a_transmission_element_carries_our_namespace():
    text = overlay.transmission_xml("j", "j_motor", overlay.ActuatorSpec(100, {"torque_constant": 0.1},
                                                                         {"stiffness": 2e4, "damping": 5}))
    element = ET.fromstring(text)
    ours = "{urn:arm-stack:urdf:1}"
    assert element.tag == "transmission" and element.get("name") == "j_transmission"
    assert element.findtext("type") == "transmission_interface/SimpleTransmission"
    assert element.find("joint").get("name") == "j"
    assert element.findtext("joint/hardwareInterface") == "hardware_interface/EffortJointInterface"
    actuator = element.find("actuator")
    assert actuator.get("name") == "j_motor" and actuator.findtext("mechanicalReduction") == "100.0"
    assert actuator.find(ours + "motor").attrib == {"torque_constant": "0.1"}
    assert actuator.find(ours + "elastic").attrib == {"stiffness": "20000.0", "damping": "5.0"}
    assert 'xmlns:arm="urn:arm-stack:urdf:1"' in text
    rigid = ET.fromstring(overlay.transmission_xml("j", "m", overlay.ActuatorSpec(2.0)))
    assert rigid.find("actuator/" + ours + "elastic") is None and rigid.find("actuator/" + ours + "motor") is None


def test_transmissions_are_added_before_the_end_and_read_back():
    base = robot(links("a", "b", "c") + joint("j", "a", "b") + joint("k", "b", "c"))
    base = base.replace(' xmlns:arm="urn:arm-stack:urdf:1"', "")
    text = overlay.add_transmissions(base, {
        "j": overlay.ActuatorSpec(50.0, {"torque_constant": 0.05, "rotor_inertia": 1e-5}, {"stiffness": 300.0}),
        "k": overlay.ActuatorSpec(10.0, {"torque_constant": 0.02})}, suffix="_drive")
    assert text.startswith(base[:base.rfind("</robot>")]) and text.endswith("</robot>\n")
    j, k = parse(text).actuators
    assert (j.name, j.joint, j.reduction, j.motor.torque_constant, j.motor.rotor_inertia, j.elastic.stiffness) == \
        ("j_drive", "j", 50.0, 0.05, 1e-5, 300.0)
    assert (k.name, k.reduction, k.elastic) == ("k_drive", 10.0, None)
    assert parse(overlay.add_transmissions(base, {"j": overlay.ActuatorSpec(1.0)})).actuators[0].name == "j_motor"


def test_the_last_end_tag_is_the_one_used_and_one_is_needed():
    text = overlay.add_transmissions("<robot><!-- </robot> --><link name='a'/></robot>", {})
    assert text == "<robot><!-- </robot> --><link name='a'/></robot>"
    assert overlay.add_transmissions("</robot>", {}) == "</robot>"
    with pytest.raises(ValueError, match="^the text has no </robot> to add transmissions before$"):
        overlay.add_transmissions("<robot/>", {})


def test_each_transmission_on_a_line_of_its_own():
    specs = {"j": overlay.ActuatorSpec(2.0), "k": overlay.ActuatorSpec(3.0, {"torque_constant": 0.5})}
    text = overlay.add_transmissions("<robot>\n</robot>\n", specs)
    assert text == ("<robot>\n  " + overlay.transmission_xml("j", "j_motor", specs["j"]) + "\n  "
                    + overlay.transmission_xml("k", "k_motor", specs["k"]) + "\n</robot>\n")


def test_a_spec_is_frozen_and_empty_by_default():
    spec = overlay.ActuatorSpec(5.0)
    assert (spec.reduction, spec.motor, spec.elastic) == (5.0, {}, {})
    assert overlay.ActuatorSpec.__dataclass_params__.frozen
