"""arm_urdf.parts: the frozen values a description is made of, their defaults, and the ideal motor."""
import dataclasses
import math

import pytest

from arm_urdf import parts as p

CLASSES = (p.Origin, p.Limit, p.Joint, p.Inertial, p.Box, p.Cylinder, p.Sphere, p.Mesh, p.Visual, p.Link, p.Motor,
           p.Elastic, p.Actuator)


def a_joint(kind: str) -> p.Joint:
    return p.Joint("j", kind, "a", "b", p.Origin(), (0.0, 0.0, 1.0), p.Limit(), 0.0, 0.0, None)


def test_an_origin_is_the_identity_and_a_limit_empty_by_default():
    assert p.Origin() == p.Origin((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert p.Origin().xyz == (0.0, 0.0, 0.0) and p.Origin().rpy == (0.0, 0.0, 0.0)
    limit = p.Limit()
    assert (limit.lower, limit.upper, limit.velocity, limit.effort) == (None, None, None, None)
    assert p.Limit(upper=2.0) == p.Limit(None, 2.0, None, None)


@pytest.mark.parametrize("kind, moving", [("revolute", True), ("continuous", True), ("prismatic", True),
                                          ("fixed", False)])
def test_every_joint_moves_but_a_fixed_one(kind, moving):
    assert a_joint(kind).moving is moving


def test_the_ideal_motor_is_one_newton_metre_per_ampere_and_the_tables_defaults():
    """docs/urdf.md: an actuator without <arm:motor> has no rotor inertia, no friction and no current limit; the
    drive's electrical defaults are 1 Ω and 2 mH."""
    motor = p.ideal_motor()
    assert motor == p.Motor(torque_constant=1.0, resistance=1.0, inductance=2e-3, rotor_inertia=0.0,
                            viscous_friction=0.0, current_limit=math.inf)
    assert p.ideal_motor() == motor and p.ideal_motor() is not motor


def test_fields_in_the_order_the_reader_fills_them():
    names = {cls.__name__: [f.name for f in dataclasses.fields(cls)] for cls in CLASSES}
    assert names["Joint"] == ["name", "type", "parent", "child", "origin", "axis", "limit", "damping", "friction",
                              "mimic"]
    assert names["Motor"] == ["torque_constant", "resistance", "inductance", "rotor_inertia", "viscous_friction",
                              "current_limit"]
    assert names["Actuator"] == ["name", "joint", "reduction", "motor", "elastic", "transmission"]
    assert names["Inertial"] == ["origin", "mass", "inertia"] and names["Elastic"] == ["stiffness", "damping"]
    assert names["Mesh"] == ["filename", "uri", "scale"] and names["Visual"] == ["geometry", "origin", "rgba"]
    assert names["Cylinder"] == ["radius", "length"] and names["Link"] == ["name", "inertial", "visuals"]


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_part_is_frozen_and_hashable(cls):
    assert cls.__dataclass_params__.frozen
    assert cls.__dataclass_params__.eq


def test_a_part_cannot_be_changed_after_reading():
    motor = p.ideal_motor()
    with pytest.raises(dataclasses.FrozenInstanceError):
        motor.torque_constant = 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.Origin().xyz = (1.0, 0.0, 0.0)
    assert len({p.Origin(), p.Origin(), p.Origin((1.0, 0.0, 0.0))}) == 2


def test_the_declared_types_are_types():
    """The annotations are what a type checker and the docs read: each resolves, a limit's fields are optional."""
    import typing
    hints = {cls.__name__: typing.get_type_hints(cls) for cls in CLASSES}
    assert set(hints["Limit"].values()) == {float | None}
    assert hints["Joint"]["mimic"] == str | None and hints["Motor"]["current_limit"] is float
