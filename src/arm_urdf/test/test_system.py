"""The urdf system's nodes from a run's settings: what runs, what each node is told, and every bad input refused
in one line before anything starts (arm_urdf.system)."""
from __future__ import annotations

import numpy as np
import pytest

from arm_common import system
from arm_common.parameters import ParameterError

pytest.importorskip("pinocchio")

HOLD = {"urdf": "rrr", "controller": "lqr", "q0": [0.4, 0.8, -0.5], "Ts": 0.001, "duration": 0.05}

TWO_JOINTS = """<?xml version="1.0"?>
<robot name="two" xmlns:arm="urn:arm-stack:urdf:1">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0 0 0.2"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="b"><inertial><origin xyz="0 0 0.2"/><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/>
    LIMIT_SHOULDER</joint>
  <joint name="elbow" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="3" effort="20"/></joint>
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="JOINT"/><actuator name="m1"><mechanicalReduction>50</mechanicalReduction>
      <arm:motor torque_constant="0.05" rotor_inertia="2e-5" ATTRIBUTE current_limit="20"/></actuator></transmission>
  <transmission name="t2"><type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow"/><actuator name="m2"><mechanicalReduction>50</mechanicalReduction>
      <arm:motor torque_constant="0.05" rotor_inertia="2e-5" current_limit="20"/>
      <arm:elastic stiffness="500" damping="1"/></actuator></transmission>
</robot>
"""
LIMIT = '<limit lower="-2" upper="2" velocity="3" effort="20"/>'


def write(tmp_path, text: str, name: str = "arm.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def two_joints(tmp_path, limit=LIMIT, joint="shoulder", attribute=""):
    return write(tmp_path, TWO_JOINTS.replace("LIMIT_SHOULDER", limit).replace("JOINT", joint)
                 .replace("ATTRIBUTE", attribute))


def resolve(**settings):
    return system.get("urdf").resolve({**HOLD, **settings})


def test_the_nodes_are_arm_controls_generic_ones_with_the_arm_and_its_motors():
    nodes = {n.name: n for n in resolve()}
    assert list(nodes) == ["reference", "lqr_pid", "feedforward", "current_driver", "sim"]
    assert [(n.package, n.executable) for n in nodes.values()] == [
        ("arm_control", "reference"), ("arm_control", "lqr_pid"), ("arm_control", "feedforward"),
        ("arm_motor_drive", "current_driver"), ("arm_sim", "sim")]
    for name in ("reference", "lqr_pid", "feedforward", "sim"):
        assert nodes[name].params["system"] == "urdf" and nodes[name].params["urdf"] == "rrr"
    driver = nodes["current_driver"].params
    assert driver["motors"] == "motor1,motor2,motor3" and driver["joints"] == "joint1,joint2,joint3"
    assert driver["command"] == "zoh" and driver["use_feedforward"] is True
    assert nodes["sim"].params["wait_for_nodes"] == "reference,lqr_pid,feedforward,current_driver,recorder"
    assert nodes["sim"].params["q0"] == [0.4, 0.8, -0.5]


@pytest.mark.parametrize("settings", [{"controller": "pd_gravity"}, {"controller": "computed_torque"},
                                      {"feedforward": "none"}])
def test_only_the_lqr_with_gravity_feedforward_has_a_feedforward_node(settings):
    nodes = {n.name: n for n in resolve(**settings)}
    assert "feedforward" not in nodes and nodes["current_driver"].params["use_feedforward"] is False


def test_the_twin_holds_a_rigid_arm_that_starts_at_rest_on_its_set_point():
    run = system.get("urdf").simulate(HOLD)
    assert len(run.t) == 51 and run.diverged_at is None
    assert np.allclose(run.x[:, 0::2], [0.4, 0.8, -0.5], atol=1e-12)   # the gravity feedforward holds it exactly


def test_the_twin_moves_point_to_point_and_ends_on_the_set_point():
    goal = [0.6, -0.4, 0.8]
    run = system.get("urdf").simulate({**HOLD, "reference": "point", "q0": [0, 0, 0], "set_point": goal,
                                       "move_start": 0.0, "move_time": 0.3, "duration": 0.8,
                                       "controller": "computed_torque"})
    assert np.max(np.abs(run.x[-1, 0::2] - goal)) < 1e-6
    assert np.max(np.abs(run.x[:, 0::2] - run.extra["x_ref"][:, 0::2])) < 1e-3


@pytest.mark.parametrize("field, change, words", [
    ("urdf", {"urdf": "/no/such/file.urdf"}, "no such file"),
    ("q0", {"q0": [0.4, 0.8]}, "3 link positions"),
    ("set_point", {"set_point": [0.0, 0.0, 9.0]}, "outside the limits"),
    ("controller", {"controller": "fuzzy"}, "lqr"),
    ("mode", {"mode": "magnetic"}, "ideal"),
    ("R_a", {"R_a": 2.0}, "only in the URDF for urdf: each motor's <arm:motor resistance>"),
    ("k_b", {"k_b": 0.1}, "<arm:motor torque_constant>"),
    ("motor_joints", {"motor_joints": "joint1"}, "a setting of the urdf stack"),
    ("flavour", {"flavour": 1}, "a setting of the urdf stack"),
])
def test_a_bad_setting_is_one_line_naming_it(field, change, words):
    with pytest.raises(ParameterError) as err:
        resolve(**change)
    message = str(err.value)
    assert f"'{field}'" in message and words in message and "\n" not in message


def test_a_bandwidth_of_another_count_than_the_motors_names_the_setting():
    with pytest.raises(ParameterError) as err:
        resolve(controller="pd_gravity", bandwidth=[1.0, 2.0])
    assert str(err.value) == ("parameter 'bandwidth' = [1.0, 2.0] is invalid: allowed one value, or 3 (one per motor: "
                              "motor1, motor2, motor3), or [] for the rule's")


@pytest.mark.parametrize("text, words", [
    ("this is not xml <", "not well-formed XML"),
    ("<?xml version='1.0'?><notarobot/>", "the root element is not <robot>"),
])
def test_a_file_that_is_not_a_urdf_is_refused(tmp_path, text, words):
    with pytest.raises(ParameterError, match=words):
        resolve(urdf=write(tmp_path, text), q0=[])


def test_a_refusal_of_the_file_or_of_the_design_is_the_whole_line_under_its_setting(tmp_path):
    from urdf_samples import links, robot, transmission
    path = write(tmp_path, "<?xml version='1.0'?><notarobot/>")
    with pytest.raises(ParameterError) as err:
        resolve(urdf=path, q0=[])
    assert str(err.value) == (f"parameter 'urdf' = '{path}' is invalid: allowed a URDF the stack can model: {path}: "
                              "<notarobot>: the root element is not <robot> (allowed: a URDF: XML with a <robot> root)")
    # an ideal motor (no current limit) on a joint without an effort limit: nothing for Bryson's rule to spend
    unbounded = robot(links("a", "b") + '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                      '<axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1"/></joint>' + transmission("j", "m"))
    with pytest.raises(ParameterError) as err:
        resolve(urdf=write(tmp_path, unbounded, "unbounded.urdf"), q0=[0.0])
    assert str(err.value) == ("parameter 'controller' = 'lqr' is invalid: allowed a design the model allows: motor "
                              "'m': no peak torque to design with (allowed: a finite current_limit in <arm:motor> or "
                              "an effort limit on its joint)")


def test_a_joint_without_the_limits_the_design_needs_is_named(tmp_path):
    urdf = two_joints(tmp_path, limit="")
    with pytest.raises(ParameterError, match="joint 'shoulder' <limit lower>: missing"):
        resolve(urdf=urdf, q0=[0.0, 0.0])


def test_a_transmission_naming_a_missing_joint_is_named(tmp_path):
    with pytest.raises(ParameterError, match="wrist"):
        resolve(urdf=two_joints(tmp_path, joint="wrist"), q0=[0.0, 0.0])


def test_an_unknown_attribute_of_our_namespace_is_named(tmp_path):
    with pytest.raises(ParameterError, match="colour"):
        resolve(urdf=two_joints(tmp_path, attribute='colour="red"'), q0=[0.0, 0.0])


def test_a_floating_base_is_refused(tmp_path):
    text = TWO_JOINTS.replace("LIMIT_SHOULDER", LIMIT).replace("JOINT", "shoulder").replace("ATTRIBUTE", "")
    text = text.replace('<joint name="shoulder" type="revolute">', '<joint name="shoulder" type="floating">')
    with pytest.raises(ParameterError, match="floating"):
        resolve(urdf=write(tmp_path, text), q0=[0.0, 0.0])


def test_a_missing_mesh_is_named(tmp_path):
    text = TWO_JOINTS.replace("LIMIT_SHOULDER", LIMIT).replace("JOINT", "shoulder").replace("ATTRIBUTE", "")
    text = text.replace('<link name="a">', '<link name="a"><visual><geometry><mesh filename="meshes/a.stl"/>'
                                           '</geometry></visual>')
    with pytest.raises(ParameterError, match="a.stl"):
        resolve(urdf=write(tmp_path, text), q0=[0.0, 0.0])


def test_a_users_own_arm_is_a_system_of_its_own_in_a_few_lines(tmp_path, monkeypatch):
    from arm_urdf.system import urdf_system
    mine = urdf_system("my_arm", two_joints(tmp_path), "two links, the elbow elastic", "arm_urdf")
    installed = system.get   # as if its package registered it (the tutorial's test builds such a package)
    monkeypatch.setattr(system, "get", lambda name: mine if name == "my_arm" else installed(name))
    monkeypatch.setattr(system, "names", lambda names=system.names(): (*names, "my_arm"))
    nodes = {n.name: n for n in mine.load("nodes")({"q0": [0.1, 0.2], "Ts": 0.001, "duration": 0.01})}
    assert nodes["sim"].params["system"] == "my_arm" and nodes["lqr_pid"].params["system"] == "my_arm"
    assert nodes["sim"].params["urdf"].endswith("arm.urdf")
    assert nodes["current_driver"].params["joints"] == "shoulder,elbow,m2"   # the elastic motor's rotor joins
