"""The urdf system's reference: the full state x̃ (rotors carry the spring twist that holds gravity), its rate,
and the poses of a node's parameters (arm_urdf.references)."""
from __future__ import annotations

import numpy as np
import pytest

from arm_common.parameters import ParameterError
from arm_urdf import references
from arm_urdf.configured_arm import arm_from_config

pytest.importorskip("pinocchio")


def cfg(**changes):
    base = {"urdf": "flex1", "q0": [], "set_point": [], "reference": "hold", "move_start": 0.0, "move_time": 1.0,
            "trajectory": ""}
    return {**base, **changes}


def test_the_poses_default_to_zero_and_to_the_start():
    model = arm_from_config(cfg())
    q0, goal = references.poses(model, cfg())
    assert q0.tolist() == [0.0] and goal.tolist() == [0.0]
    q0, goal = references.poses(model, cfg(q0=[0.3]))
    assert q0.tolist() == [0.3] and goal.tolist() == [0.3]
    assert references.poses(model, cfg(q0=[0.3], set_point=[1.0]))[1].tolist() == [1.0]


@pytest.mark.parametrize("field, value, words", [("q0", [0.1, 0.2], r"1 link positions \(link\) or \[\]"),
                                                 ("set_point", [4.0], "within the joints' limits"),
                                                 ("q0", [-3.5], "within the joints' limits")])
def test_a_pose_of_the_wrong_size_or_out_of_the_limits_names_its_parameter(field, value, words):
    with pytest.raises(ParameterError, match=f"'{field}'.*{words}"):
        references.poses(arm_from_config(cfg()), cfg(**{field: value}))


def test_a_held_elastic_joint_has_its_rotor_ahead_by_the_twist_that_holds_gravity():
    model = arm_from_config(cfg())
    x_ref, rate = references.reference(model, cfg(set_point=[1.0]), 0.7)
    k, mgl = 100.0, 1.0 * 9.81 * 0.3                       # flex1.urdf: spring 100 N·m/rad, M g L
    assert x_ref[0] == 1.0 and x_ref[1] == 0.0
    assert x_ref[2] == pytest.approx(1.0 + mgl * np.sin(1.0) / k, rel=1e-12)   # θ̃ = q̃ + g(q̃)/k
    assert np.all(rate == 0.0)


def test_a_point_move_is_the_quintic_and_its_rate_carries_the_acceleration():
    model = arm_from_config(cfg())
    c = cfg(reference="point", q0=[0.0], set_point=[1.0], move_start=0.5, move_time=2.0)
    assert references.link_motion(model, c, 0.2)[0].tolist() == [0.0]
    q, v, a = references.link_motion(model, c, 1.5)                 # s = 1/2: the quintic's midpoint
    assert q[0] == pytest.approx(0.5) and v[0] == pytest.approx(15 / 16) and a[0] == pytest.approx(0.0, abs=1e-12)
    x_ref, rate = references.reference(model, c, 1.0)               # s = 1/4
    s = 0.25
    assert x_ref[1] == pytest.approx(30 * s ** 2 * (1 - s) ** 2 / 2.0)
    assert rate[1] == pytest.approx(60 * s * (1 - s) * (1 - 2 * s) / 4.0) and rate[3] == rate[1]
    assert rate[0] == x_ref[1] and rate[2] == x_ref[3]


def test_a_trajectory_file_sets_the_design_pose_to_its_last_row(tmp_path):
    rows = tmp_path / "rows.csv"
    rows.write_text("t, link\n0, 0.0\n1, 0.4\n2, 0.9\n")
    model = arm_from_config(cfg())
    c = cfg(reference="trajectory", trajectory=str(rows))
    assert references.poses(model, c)[1].tolist() == [0.9]
    assert references.link_motion(model, c, 1.0)[0][0] == pytest.approx(0.4)
    assert references.link_motion(model, c, 5.0)[0].tolist() == [0.9]


def test_an_unknown_reference_kind_is_refused():
    with pytest.raises(ValueError, match="'reference' = 'circle'"):
        references.link_motion(arm_from_config(cfg()), cfg(reference="circle"), 0.0)


@pytest.mark.parametrize("change, message", [
    ({"q0": [0.1, 0.2]}, "parameter 'q0' = [0.1, 0.2] is invalid: allowed 1 link positions (link) or []"),
    ({"set_point": [4.0]}, "parameter 'set_point' = [4.0] is invalid: allowed positions within the joints' limits "
                           "(set_point of joint 'link': 4 is outside the limits (allowed: [-3.14159, 3.14159]))"),
    ({"q0": [-3.5]}, "parameter 'q0' = [-3.5] is invalid: allowed positions within the joints' limits (q0 of joint "
                     "'link': -3.5 is outside the limits (allowed: [-3.14159, 3.14159]))"),
])
def test_a_bad_pose_is_one_line_naming_the_parameter_and_flex1s_limits_of_pi(change, message):
    with pytest.raises(ParameterError) as caught:
        references.poses(arm_from_config(cfg()), cfg(**change))
    assert str(caught.value) == message


def test_an_unknown_kind_names_the_three():
    with pytest.raises(ValueError) as caught:
        references.link_motion(arm_from_config(cfg()), cfg(reference="circle"), 0.0)
    assert str(caught.value) == "parameter 'reference' = 'circle' is invalid: allowed hold, point, trajectory"


def test_a_set_point_given_beside_a_trajectory_is_the_design_pose(tmp_path):
    rows = tmp_path / "rows.csv"
    rows.write_text("t, link\n0, 0.0\n1, 0.4\n")
    c = cfg(reference="trajectory", trajectory=str(rows), set_point=[0.1], q0=[0.2])
    assert references.poses(arm_from_config(cfg()), c)[0].tolist() == [0.2]
    assert references.poses(arm_from_config(cfg()), c)[1].tolist() == [0.1]


def test_a_rigid_arms_reference_rate_is_its_links_velocity_and_acceleration():
    model = arm_from_config(cfg(urdf="rrr"))
    c = cfg(urdf="rrr", reference="point", q0=[0.0, 0.0, 0.0], set_point=[1.0, -1.0, 0.5], move_start=0.0,
            move_time=1.0)
    x_ref, rate = references.reference(model, c, 0.25)
    s = 0.25                                               # the quintic's s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its rates
    ds, dds = 30 * s ** 2 * (1 - s) ** 2, 60 * s * (1 - s) * (1 - 2 * s)
    np.testing.assert_allclose(x_ref[1::2], np.array([1.0, -1.0, 0.5]) * ds, rtol=1e-12)
    np.testing.assert_allclose(rate[1::2], np.array([1.0, -1.0, 0.5]) * dds, rtol=1e-12)
    np.testing.assert_array_equal(rate[0::2], x_ref[1::2])
    assert x_ref[0] == pytest.approx(10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5, rel=1e-12)


def test_a_pose_of_the_wrong_size_names_every_link():
    with pytest.raises(ParameterError) as caught:
        references.poses(arm_from_config(cfg(urdf="rrr")), cfg(urdf="rrr", q0=[0.1]))
    assert str(caught.value) == ("parameter 'q0' = [0.1] is invalid: allowed 3 link positions (joint1, joint2, joint3) "
                                 "or []")


def test_a_reference_is_prepared_once_for_each_set_of_values():
    """The reference node passes the same parameters each step: their reference is built once, and parameters
    changed in place (a live re-configuration) get a reference of their own."""
    model = arm_from_config(cfg())
    c = cfg(reference="point", q0=[0.0], set_point=[1.0], move_start=0.0, move_time=2.0)
    assert references.prepared(model, c) is references.prepared(model, dict(c))
    assert references.reference(model, c, 1.0)[0][0] == pytest.approx(0.5)          # the midpoint of 0 → 1
    c["set_point"] = [0.6]
    assert references.prepared(model, c) is not references.prepared(model, cfg(set_point=[1.0]))
    assert references.reference(model, c, 1.0)[0][0] == pytest.approx(0.3)          # the midpoint of 0 → 0.6
    held = references.link_motion(model, cfg(set_point=[0.2]), 0.0)
    held[0][0] = 9.0                                                               # the caller's own arrays
    assert references.link_motion(model, cfg(set_point=[0.2]), 0.0)[0].tolist() == [0.2]


def test_two_elastic_links_each_rotor_gets_its_links_rate():
    """flex2 through its URDF, a quintic from 0 to (0.6, −0.4) over 2 s, at s = 1/4: the rate is (q̇, q̈) on the
    links and each link's on its rotor; the poses' faults name every link."""
    model = arm_from_config(cfg(urdf="flex2"))
    c = cfg(urdf="flex2", reference="point", q0=[0.0, 0.0], set_point=[0.6, -0.4], move_start=0.0, move_time=2.0)
    x_ref, rate = references.reference(model, c, 0.5)
    s, step = 0.25, np.array([0.6, -0.4])
    v, a = step * 30 * s ** 2 * (1 - s) ** 2 / 2.0, step * 60 * s * (1 - s) * (1 - 2 * s) / 4.0
    np.testing.assert_allclose(rate[0::2], x_ref[1::2], rtol=1e-15)
    np.testing.assert_allclose(rate[1::2], np.concatenate([a, a]), rtol=1e-12)
    np.testing.assert_allclose(x_ref[1::2], np.concatenate([v, v]), rtol=1e-12)
    with pytest.raises(ParameterError) as caught:
        references.poses(model, cfg(urdf="flex2", q0=[0.1]))
    assert str(caught.value) == "parameter 'q0' = [0.1] is invalid: allowed 2 link positions (link1, link2) or []"
    with pytest.raises(ParameterError) as caught:
        references.poses(model, cfg(urdf="flex2", set_point=[9.0, 0.1]))
    assert str(caught.value) == ("parameter 'set_point' = [9.0, 0.1] is invalid: allowed positions within the "
                                 "joints' limits (set_point of joint 'link1': 9 is outside the limits (allowed: "
                                 "[-3.14159, 3.14159]))")
    with pytest.raises(ValueError) as caught:
        references.link_motion(model, cfg(urdf="flex2", reference="circle"), 0.0)
    assert str(caught.value) == "parameter 'reference' = 'circle' is invalid: allowed hold, point, trajectory"
