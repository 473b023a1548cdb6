"""Motors and springs added to a URDF that has none: the text of the file with one ROS 1 ``<transmission>``
per joint appended before ``</robot>``, carrying our namespace's ``<arm:motor>`` and ``<arm:elastic>``.

The rest of the file (comments, formatting) is left as it was, so the result reads as the original plus the
actuators and can be saved as a URDF of its own.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from arm_urdf import schema

ET.register_namespace("arm", schema.NAMESPACE)


@dataclass(frozen=True)
class ActuatorSpec:
    """One joint's actuator: its reduction, and the attributes of ``<arm:motor>`` / ``<arm:elastic>``
    (empty `motor`: an ideal motor; empty `elastic`: a rigid transmission)."""
    reduction: float
    motor: dict = field(default_factory=dict)
    elastic: dict = field(default_factory=dict)


def transmission_xml(joint: str, actuator: str, spec: ActuatorSpec) -> str:
    """The ``<transmission>`` element of one joint, as text."""
    ours = "{" + schema.NAMESPACE + "}"
    element = ET.Element("transmission", name=f"{joint}_transmission")
    ET.SubElement(element, "type").text = "transmission_interface/SimpleTransmission"
    ET.SubElement(ET.SubElement(element, "joint", name=joint), "hardwareInterface").text = \
        "hardware_interface/EffortJointInterface"
    motor = ET.SubElement(element, "actuator", name=actuator)
    ET.SubElement(motor, "mechanicalReduction").text = repr(float(spec.reduction))
    if spec.motor:
        ET.SubElement(motor, ours + "motor", {k: repr(float(v)) for k, v in spec.motor.items()})
    if spec.elastic:
        ET.SubElement(motor, ours + "elastic", {k: repr(float(v)) for k, v in spec.elastic.items()})
    return ET.tostring(element, encoding="unicode")


def add_transmissions(text: str, specs: dict, suffix: str = "_motor") -> str:
    """`text` with a transmission for every joint of `specs` (joint name → `ActuatorSpec`), the actuator
    named JOINT + `suffix`. The result is parsed (and validated) like any URDF."""
    end = text.rfind("</robot>")
    if end < 0:
        raise ValueError("the text has no </robot> to add transmissions before")
    added = "".join(f"  {transmission_xml(joint, joint + suffix, spec)}\n" for joint, spec in specs.items())
    return text[:end] + added + text[end:]
