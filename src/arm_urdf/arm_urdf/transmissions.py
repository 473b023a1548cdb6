"""The actuators behind the joints, from a URDF's transmissions: the ROS 1 form and the ros2_control form,
read alike (a SimpleTransmission: one joint, one actuator, reduction N = motor speed / joint speed, default 1),
with our namespace's ``<arm:motor>`` and ``<arm:elastic>`` inside the actuator (`arm_urdf.schema`)::

    <transmission name="t1">                                   <!-- ROS 1 -->
      <type>transmission_interface/SimpleTransmission</type>
      <joint name="j1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
      <actuator name="m1"><mechanicalReduction>100</mechanicalReduction></actuator>
    </transmission>
    <ros2_control name="arm" type="system">                    <!-- ros2_control -->
      <transmission name="t1"><plugin>transmission_interface/SimpleTransmission</plugin>
        <actuator name="m1" role="actuator1"/>
        <joint name="j1" role="joint1"><mechanical_reduction>100</mechanical_reduction></joint>
      </transmission>
    </ros2_control>
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

from arm_urdf import schema
from arm_urdf.errors import UrdfError
from arm_urdf.parts import Actuator, Elastic, Joint, Motor, ideal_motor
from arm_urdf.values import number

OURS = "{" + schema.NAMESPACE + "}"
REDUCTION_TAGS = ("mechanicalReduction", "mechanical_reduction")


def actuators(root: ET.Element, joints: tuple[Joint, ...], path) -> tuple[Actuator, ...]:
    """Every transmission's actuator (robot-level ``<transmission>`` and ``<ros2_control>/<transmission>``),
    checked against the joints."""
    elements = root.findall("transmission") + root.findall("ros2_control/transmission")
    found = tuple(_actuator(e, index, path) for index, e in enumerate(elements))
    _check_actuators(found, joints, path)
    return found


def _actuator(element: ET.Element, index: int, path) -> Actuator:
    """The actuator of a SimpleTransmission in either form (module docstring)."""
    name = element.get("name") or f"#{index}"
    where = f"transmission {name!r}"
    kind = element.findtext("type") or element.findtext("plugin") or element.get("type") or "SimpleTransmission"
    if not kind.strip().endswith("SimpleTransmission"):
        raise UrdfError(path, f"{where} type", f"{kind.strip()!r} is not modelled", "a SimpleTransmission")
    joints, actuators = element.findall("joint"), element.findall("actuator")
    if len(joints) != 1 or len(actuators) != 1:
        raise UrdfError(path, where, f"{len(joints)} joints and {len(actuators)} actuators",
                        "one <joint> and one <actuator> (a SimpleTransmission)")
    joint, actuator = joints[0].get("name"), actuators[0].get("name")
    if not joint or not actuator:
        raise UrdfError(path, f"{where} <{'joint' if not joint else 'actuator'} name>", "missing",
                        "a name on the transmission's <joint> and <actuator>")
    where = f"{where} <actuator {actuator!r}>"
    motor, elastic = _motor_and_spring(actuators[0], path, where)
    return Actuator(actuator, joint, _reduction(element, path, where), motor, elastic, name)


def _reduction(transmission: ET.Element, path, where: str) -> float:
    found = [child for part in ("joint", "actuator") for element in transmission.findall(part)
             for child in element if child.tag in REDUCTION_TAGS]
    if len(found) > 1:
        raise UrdfError(path, f"{where} reduction", f"given {len(found)} times", "one mechanical reduction")
    if not found:
        return 1.0
    return number((found[0].text or "").strip(), path, f"{where} <{found[0].tag}>", low=0.0, low_open=True)


def _motor_and_spring(actuator: ET.Element, path, where: str) -> tuple[Motor, Elastic | None]:
    motors, springs = actuator.findall(OURS + "motor"), actuator.findall(OURS + "elastic")
    if len(motors) > 1 or len(springs) > 1:
        raise UrdfError(path, where, f"{len(motors)} <arm:motor> and {len(springs)} <arm:elastic>",
                        "at most one of each")
    motor = ideal_motor() if not motors else \
        Motor(**schema.validate("motor", motors[0].attrib, path, f"{where} <arm:motor>"))
    if not springs:
        return motor, None
    elastic = Elastic(**schema.validate("elastic", springs[0].attrib, path, f"{where} <arm:elastic>"))
    if motor.rotor_inertia <= 0.0:
        raise UrdfError(path, f"{where} <arm:elastic>", "a spring needs the rotor's inertia",
                        "<arm:motor rotor_inertia> > 0 beside <arm:elastic>")
    return motor, elastic


def _check_actuators(actuators: tuple[Actuator, ...], joints: tuple[Joint, ...], path) -> None:
    by_name = {j.name: j for j in joints}
    driven = set()
    for a in actuators:
        where = f"transmission {a.transmission!r} <joint name>"
        if a.joint not in by_name:
            raise UrdfError(path, where, f"no joint {a.joint!r}", "the name of a <joint> of the file")
        if not by_name[a.joint].moving:
            raise UrdfError(path, where, f"joint {a.joint!r} is fixed", "a revolute, continuous or prismatic joint")
        if a.joint in driven:
            raise UrdfError(path, where, f"joint {a.joint!r} has a second transmission", "one transmission per joint")
        driven.add(a.joint)
        if a.elastic is not None and a.name in by_name:
            raise UrdfError(path, f"actuator {a.name!r}", "an elastic actuator named like a joint (its rotor is "
                            "published under the actuator's name)", "an actuator name no joint has")
