"""The model of a node's parameters, built once per configuration (arm_urdf.configured_arm)."""
from __future__ import annotations

import numpy as np
import pytest

from arm_urdf import configured_arm
from arm_urdf.builtin import description

pytest.importorskip("pinocchio")


def test_the_same_configuration_gives_the_same_model_and_another_gives_another():
    a = configured_arm.arm_from_config({"urdf": "rrr"})
    assert configured_arm.arm_from_config({"urdf": "rrr"}) is a
    b = configured_arm.arm_from_config({"urdf": "rrr", "payload_mass": 1.0})
    assert b is not a and b.mass(np.zeros(3))[0, 0] > a.mass(np.zeros(3))[0, 0]


def test_the_gravity_is_the_settings_own_else_a_hand_written_arms_g():
    assert configured_arm.options({"urdf": "flex2", "gravity": [0.0, 0.0, -1.0]})[2] == (0.0, 0.0, -1.0)
    assert configured_arm.options({"urdf": "flex2", "g": 9.8})[2] == (0.0, 0.0, -9.8)
    assert configured_arm.options({"urdf": "flex2"})[2] == (0.0, 0.0, -9.81)


def test_a_payload_on_the_end_of_the_chain_weighs_on_every_joint():
    bare = configured_arm.arm_from_config({"urdf": "rrr"})
    loaded = configured_arm.arm_from_config({"urdf": "rrr", "payload_mass": 2.0})
    q = np.array([0.3, 0.2, -0.4])
    extra = loaded.gravity(q) - bare.gravity(q)
    assert np.all(np.abs(extra) > 1e-6)   # 2 kg at the tool: a torque on all three joints


def test_the_end_of_the_chain_is_the_last_link_down_fixed_joints_that_do_not_branch():
    assert configured_arm.last_link(description("rrr")) == "tool"
    assert configured_arm.last_link(description("flex1")) == "bar"


def test_the_options_of_a_configuration_with_its_defaults_filled_in():
    assert configured_arm.options({"urdf": "rrr"}) == ("rrr", 0.0, (0.0, 0.0, -9.81), 0.0, "", (0.0, 0.0, 0.0))
    given = {"urdf": "flex1", "default_reduction": 50, "gravity": [1, 0, -9], "payload_mass": 2, "payload_link": "bar",
             "payload_xyz": [0, 0.5, 1], "Ts": 1e-3}
    got = configured_arm.options(given)
    assert got == ("flex1", 50.0, (1.0, 0.0, -9.0), 2.0, "bar", (0.0, 0.5, 1.0))
    assert all(type(v) is float for v in (got[1], got[3], *got[2], *got[5]))
    assert configured_arm.options({"urdf": "rrr", "gravity": None, "g": 3})[2] == (0.0, 0.0, -3.0)


def rrr_payload_gravity(q, m, lever, on_link=3):
    """The payload's share of g(q) on rrr, by hand: the bars of 1 m turn about −y in the x-z plane, so a mass m at
    `lever` along bar k is at height z = Σ_{i<k} sin(q1+…+qi) + lever sin(q1+…+qk) and τ_j = ∂(m g z)/∂q_j."""
    g, cum = 9.81, np.cumsum(q)
    levers = [1.0] * (on_link - 1) + [lever]
    return np.array([m * g * sum(l * np.cos(cum[i]) for i, l in enumerate(levers) if i >= j) for j in range(3)])


def test_a_payload_at_the_end_of_the_chain_is_the_mass_there():
    bare = configured_arm.arm_from_config({"urdf": "rrr"})
    q = np.array([0.3, 0.2, -0.4])
    at_tool = configured_arm.arm_from_config({"urdf": "rrr", "payload_mass": 2.0})
    np.testing.assert_allclose(at_tool.gravity(q) - bare.gravity(q), rrr_payload_gravity(q, 2.0, 1.0), rtol=1e-12)
    beyond = configured_arm.arm_from_config({"urdf": "rrr", "payload_mass": 2.0, "payload_xyz": [0.2, 0.0, 0.0]})
    np.testing.assert_allclose(beyond.gravity(q) - bare.gravity(q), rrr_payload_gravity(q, 2.0, 1.2), rtol=1e-12)


def test_a_payload_on_a_link_named():
    bare = configured_arm.arm_from_config({"urdf": "rrr"})
    q = np.array([-0.5, 0.9, 0.4])
    mid = configured_arm.arm_from_config({"urdf": "rrr", "payload_mass": 1.5, "payload_link": "bar2",
                                          "payload_xyz": [0.5, 0.0, 0.0]})
    np.testing.assert_allclose(mid.gravity(q) - bare.gravity(q), rrr_payload_gravity(q, 1.5, 0.5, on_link=2),
                               rtol=1e-12, atol=1e-12)


def test_no_payload_mass_is_no_payload_link():
    arm = configured_arm.arm_from_config({"urdf": "rrr", "payload_mass": 0.0, "payload_link": "nowhere"})
    assert [link.name for link in arm.description.links] == ["base", "bar1", "bar2", "bar3", "tool"]


def rrr_bars_gravity(q, gravity):
    """g(q) of rrr's bars (5, 2, 1 kg at mid-length) under `gravity` in the x-z plane, by hand: bar k's centre at
    Σ_{i<k} u(c_i) + 0.5 u(c_k) with u(c) = (cos c, sin c) and c_i = q1+…+qi; τ_j = −Σ m_k gravity·∂p_k/∂q_j."""
    cum = np.cumsum(q)
    du = np.array([[-np.sin(c), np.cos(c)] for c in cum])          # ∂u(c_i)/∂c_i, (x, z)
    gxz = np.array([gravity[0], gravity[2]])
    tau = np.zeros(3)
    for k, m in enumerate((5.0, 2.0, 1.0)):
        for i in range(k + 1):
            lever = 0.5 if i == k else 1.0
            tau[:i + 1] -= m * lever * (gxz @ du[i])
    return tau


def test_the_gravity_of_the_configuration_is_the_models():
    q = np.array([0.3, 0.2, -0.4])
    for gravity in ([0.0, 0.0, -9.81], [-9.81, 0.0, 0.0], [2.0, 5.0, -1.0]):
        arm = configured_arm.arm_from_config({"urdf": "rrr", "gravity": gravity})
        np.testing.assert_allclose(arm.gravity(q), rrr_bars_gravity(q, gravity), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(configured_arm.arm_from_config({"urdf": "rrr", "gravity": [0, 0, 0]}).gravity(q),
                                  np.zeros(3))


def test_a_default_reduction_gives_an_ideal_motor_to_a_joint_without_one(tmp_path):
    from urdf_samples import joint, links, robot
    path = tmp_path / "bare.urdf"
    path.write_text(robot(links("a", "b") + joint("j", "a", "b")))
    passive = configured_arm.arm_from_config({"urdf": str(path)})
    assert passive.motor_names == ()
    driven = configured_arm.arm_from_config({"urdf": str(path), "default_reduction": 50.0})
    assert len(driven.motor_names) == 1
    np.testing.assert_array_equal(driven.torque_per_current, [50.0])    # N k_t, the ideal motor's 1 N·m/A


def test_the_last_link_stops_where_the_fixed_joints_branch():
    from arm_urdf.description import parse
    from urdf_samples import joint, links, robot
    hand = parse(robot(links("a", "b", "palm", "f1", "f2") + joint("j", "a", "b") + joint("w", "b", "palm", "fixed")
                       + joint("k1", "palm", "f1", "fixed") + joint("k2", "palm", "f2", "fixed")))
    assert configured_arm.last_link(hand) == "palm"
    plain = parse(robot(links("a", "b", "c") + joint("j", "a", "b") + joint("k", "b", "c")))
    assert configured_arm.last_link(plain) == "c"
