"""The Panda of example-robot-data (skipped without the wheel): 7 DOF with its meshes, rigid and series-elastic
transmissions added by the overlay, held against gravity by the LQR designed from its model."""
import json
from importlib.metadata import PackageNotFoundError

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_urdf import panda
from arm_urdf.model import UrdfArm
from arm_urdf.plant import UrdfPlant

# --- without the wheel (these run everywhere) ------------------------------------------------------------------

def test_without_the_wheel_the_panda_is_a_file_not_found_naming_the_install(monkeypatch):
    """What the fixtures below skip on: the wheel's absence is FileNotFoundError, never an ImportError."""
    def absent(name):
        assert name == "example-robot-data"
        raise PackageNotFoundError(name)
    monkeypatch.setattr(panda, "distribution", absent)
    for call in (panda.share_folder, panda.panda_text, panda.panda_description):
        with pytest.raises(FileNotFoundError, match="^the Panda needs the example-robot-data wheel: "
                                                    r"\./arm install panda$"):
            call()


def test_a_wheel_without_the_panda_urdf_is_a_file_not_found_naming_the_place(monkeypatch, tmp_path):
    class Wheel:
        def locate_file(self, relative):
            assert relative == "cmeel.prefix/share"
            return tmp_path
    monkeypatch.setattr(panda, "distribution", lambda name: Wheel())
    with pytest.raises(FileNotFoundError) as caught:
        panda.share_folder()
    assert str(caught.value) == f"example-robot-data has no {panda.PANDA_URDF} under {tmp_path}"
    (tmp_path / panda.PANDA_URDF).parent.mkdir(parents=True)
    (tmp_path / panda.PANDA_URDF).write_text("<robot/>")
    assert panda.share_folder() == tmp_path


def test_the_ready_pose_is_frankas_and_where_panda_move_starts():
    import math
    from pathlib import Path

    import yaml
    assert panda.READY_POSE == pytest.approx((0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2,
                                              math.pi / 4), abs=1e-8)
    scenario = Path(panda.__file__).parents[1] / "scenarios" / "panda-move.yaml"
    assert tuple(yaml.safe_load(scenario.read_text())["settings"]["q0"]) == panda.READY_POSE


def test_the_rigid_text_has_no_spring_and_the_elastic_one_a_spring_per_joint(monkeypatch, tmp_path):
    monkeypatch.setattr(panda, "share_folder", lambda: tmp_path)
    (tmp_path / panda.PANDA_URDF).parent.mkdir(parents=True)
    joints = "".join(f'<joint name="{j}" type="revolute"><parent link="a"/><child link="b"/>'
                     '<limit effort="1" velocity="1" lower="-1" upper="1"/></joint>' for j in panda.JOINTS)
    (tmp_path / panda.PANDA_URDF).write_text(f'<robot name="panda"><link name="a"/><link name="b"/>{joints}</robot>')
    assert "elastic" not in panda.panda_text() and panda.panda_text().count("<transmission") == 7
    assert panda.panda_text(elastic=True).count("elastic") >= 7


def test_the_drive_numbers_of_the_module_docstring():
    assert panda.JOINTS == tuple(f"panda_joint{k}" for k in range(1, 8)) and len(panda.READY_POSE) == 7
    for k, joint in enumerate(panda.JOINTS):
        spec, spring = panda.ACTUATORS[joint], panda.ELASTIC[joint]
        large = k < 4
        assert spec.reduction == 100.0 and spec.elastic == {}
        assert (spec.motor["torque_constant"], spec.motor["current_limit"], spec.motor["rotor_inertia"]) == \
            ((0.1, 10.0, 1e-5) if large else (0.03, 5.0, 5e-6))
        assert spec.motor["viscous_friction"] == 1e-5
        assert (spec.motor["resistance"], spec.motor["inductance"]) == ((0.5, 4e-4) if large else (1.5, 1e-3))
        tau_e = spec.motor["inductance"] / spec.motor["resistance"]
        assert tau_e == pytest.approx(0.8e-3 if large else 0.67e-3, rel=0.01)
        assert spring == ({"stiffness": 2e4, "damping": 5.0} if large else {"stiffness": 1e4, "damping": 2.0})
        # the rotor against a held link: sqrt(k / N² J_m) = 447 rad/s, 5 % of critical damping 2 sqrt(k N² J_m)
        reflected = spec.reduction ** 2 * spec.motor["rotor_inertia"]
        assert np.sqrt(spring["stiffness"] / reflected) == pytest.approx(447.2, abs=0.1)
        assert spring["damping"] / (2 * np.sqrt(spring["stiffness"] * reflected)) == pytest.approx(0.056, abs=0.02)


# --- the Panda (skipped without the wheel) ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def share():
    """The wheel's share folder; skipped only where the wheel is not installed (with it, a Panda not found
    where the code looks is a failure)."""
    try:
        panda.distribution("example-robot-data")
    except PackageNotFoundError:
        pytest.skip("the example-robot-data wheel is not installed: ./arm install panda")
    return panda.share_folder()


@pytest.fixture(scope="module")
def rigid(share):
    return UrdfArm(panda.panda_description())


@pytest.fixture(scope="module")
def elastic(share):
    return UrdfArm(panda.panda_description(elastic=True))


def test_seven_joints_and_the_meshes_inside_the_wheel(share, rigid):
    desc = panda.panda_description()
    assert rigid.joint_names == panda.JOINTS and rigid.motor_names == tuple(j + "_motor" for j in panda.JOINTS)
    meshes = [v.geometry.filename for link in desc.links for v in link.visuals]
    assert len(meshes) == 11 and all(m.startswith(str(share)) and m.endswith(".dae") for m in meshes)
    assert {j.name for j in desc.joints if j.type == "fixed"} >= set(panda.FINGERS)
    assert rigid.description.path == share / panda.PANDA_URDF


def test_the_fingers_are_locked_closed_their_mass_in_the_hand(share, rigid):
    import pinocchio as pin
    full = pin.buildModelFromUrdf(str(share / panda.PANDA_URDF))
    fingers = [full.getJointId(name) for name in panda.FINGERS]
    reduced = pin.buildReducedModel(full, fingers, pin.neutral(full))
    data = reduced.createData()
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(rigid.limits.lower, rigid.limits.upper)
        np.testing.assert_allclose(rigid.gravity(q), pin.computeGeneralizedGravity(reduced, data, q), rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_allclose(rigid.mass(q) - np.diag(rigid.rotor_inertia), pin.crba(reduced, data, q),
                                   rtol=1e-12, atol=1e-12)


def test_the_drives_cover_the_urdfs_effort_limits(rigid):
    peak = rigid.torque_per_current * rigid.current_limits
    np.testing.assert_allclose(peak, [100.0] * 4 + [15.0] * 3, rtol=1e-12)
    assert np.all(peak >= rigid.limits.effort)
    np.testing.assert_allclose(rigid.rotor_inertia, [0.1] * 4 + [0.05] * 3, rtol=1e-12)


def test_the_series_elastic_variant_publishes_a_rotor_per_joint(elastic):
    assert elastic.joint_names == panda.JOINTS + tuple(j + "_motor" for j in panda.JOINTS)
    np.testing.assert_array_equal(elastic.stiffness, [2e4] * 4 + [1e4] * 3)
    np.testing.assert_array_equal(elastic.spring_damping, [5.0] * 4 + [2.0] * 3)
    x, i = elastic.equilibrium(panda.READY_POSE)
    assert np.abs(elastic.derivative(x, i)).max() < 1e-9
    twist = x[14::2] - x[0:14:2]
    assert 1e-5 < np.abs(twist).max() < 2e-3            # tens of N·m of gravity on a 2e4 N·m/rad spring


def hold(arm, law_of, seconds=1.0, offset=0.05):
    """The closed loop at 1 kHz (10 RK4 sub-steps) from every joint 0.05 rad off the ready pose."""
    from arm_control.model_based.protocol import reference_state
    plant = UrdfPlant(arm, 1e-3, 10)
    x_ref = reference_state(arm, panda.READY_POSE)
    x = x_ref + np.where(np.arange(arm.state_size) % 2 == 0, offset, 0.0)
    law = law_of(arm)
    for _ in range(int(seconds * 1000)):
        current = law.current(x, x_ref)
        x = plant.step(x, MotorLaw(current=current))
    return x, x_ref, current, law


@pytest.mark.parametrize("variant", ["rigid", "elastic"])
def test_the_lqr_holds_the_panda_against_gravity(variant, request):
    from arm_control.model_based.lqr import Lqr
    arm = request.getfixturevalue(variant)
    x, x_ref, current, law = hold(arm, lambda a: Lqr(a, panda.READY_POSE, Ts=1e-3))
    assert np.abs(x - x_ref).max() < 1e-9
    np.testing.assert_allclose(current, law.i_star, atol=1e-6)
    assert np.abs(law.i_star).max() > 1.0 and json.dumps(law.record(), allow_nan=False)


def test_what_the_elasticity_costs_in_the_closed_loop_poles(rigid, elastic):
    """The same rule designs both (Bryson's weights on the links' states, continuous LQR at the ready pose), so
    the elastic design's 14 slow poles are the rigid design's, moved only by the springs' compliance: measured
    within 4.7 % of them, the slowest −25.54 ± 21.95j against −25.50 ± 22.04j. The other 14 are the rotors
    ringing on their springs, 458–1321 rad/s, left near their open-loop damping ζ 0.058–0.132 (closed loop
    0.062–0.135): the specification does not ask to damp them. Gains: 327 A/rad at most against 270."""
    from arm_control.model_based.lqr import Lqr
    stiff, soft = Lqr(rigid, panda.READY_POSE), Lqr(elastic, panda.READY_POSE)
    assert len(stiff.poles) == 14 and len(soft.poles) == 28
    damping = {name: -law.poles.real / np.abs(law.poles) for name, law in (("rigid", stiff), ("elastic", soft))}
    assert damping["rigid"].min() > 0.7

    def ordered(poles):
        return np.array(sorted(poles, key=lambda p: (round(p.real, 6), p.imag)))

    slow = ordered(sorted(soft.poles, key=abs)[:14])
    assert np.max(np.abs(slow - ordered(stiff.poles)) / np.abs(ordered(stiff.poles))) < 0.06
    assert soft.poles.real.max() == pytest.approx(stiff.poles.real.max(), abs=0.1)
    A, _ = elastic.linearise(soft.x_star, soft.i_star)
    opened = np.linalg.eigvals(A)
    opened = opened[np.abs(opened) > 300.0]
    ringing = soft.poles[np.abs(soft.poles) > 300.0]
    assert len(ringing) == len(opened) == 14 and np.all((np.abs(ringing) > 450.0) & (np.abs(ringing) < 1400.0))
    assert damping["elastic"][np.abs(soft.poles) > 300.0].min() >= (-opened.real / np.abs(opened)).min() > 0.05
