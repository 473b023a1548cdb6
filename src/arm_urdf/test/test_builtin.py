"""The URDFs of our own arms through the stack's loop (the twin, which a lockstep run equals bit for bit): each
gives its hand-written, physically consistent model's joint states and currents, to a relative tolerance of the
largest value of each signal — 1e-12 for flex1 and rrr (both integrated with the same RK4 sub-steps) and 1e-8
for flex2 (the same exponential stepper, whose Jacobian comes from central differences in the hand-written model
and from Pinocchio's analytical derivatives here: φ rounds differently)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from arm_common import scenarios, system
from arm_urdf import builtin

pytest.importorskip("pinocchio")


def measured(system_name: str, nodes, run):
    """/joint_states of a twin run as the sim publishes them: (positions, velocities) by joint name."""
    sim = next(n for n in nodes if n.name == "sim").params
    plant = system.get(system_name).make_plant(sim)
    applied = [np.zeros(len(plant.motor_names))] + list(run.current)
    rows = [plant.measure(x, i) for x, i in zip(run.x, applied)]
    return plant.joint_names, np.array([r[0] for r in rows]), np.array([r[1] for r in rows])


def both_twins(urdf: str, scenario: str, overrides: dict):
    scn = scenarios.load(scenario).with_overrides(overrides)
    arm = system.get(scn.system)
    nodes = arm.resolve(scn.settings)
    from_file = [dataclasses.replace(n, params={**n.params, "urdf": urdf}) if n.name == "sim" else n for n in nodes]
    twin = arm.load("twin")
    hand, ours = twin(nodes), twin(from_file)
    return measured(scn.system, nodes, hand), measured(scn.system, from_file, ours), hand, ours


def relative(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(a)))


def test_every_built_in_name_is_a_description_and_a_text():
    for name in builtin.OWN:
        described = builtin.description(name)
        assert described.name == name and f'name="{name}"' in builtin.text(name)


def test_a_urdf_setting_that_names_nothing_says_what_is_allowed():
    with pytest.raises(ValueError, match="no such file .*allowed: a URDF file, package://PACKAGE/PATH, or one of "
                                         "flex1, flex2, rrr, panda, panda-elastic"):
        builtin.description("my-arm")
    with pytest.raises(ValueError, match="urdf: empty"):
        builtin.description("")

def test_the_names_it_knows():
    assert builtin.OWN == ("flex1", "flex2", "rrr") and builtin.PANDAS == {"panda": False, "panda-elastic": True}
    assert builtin.NAMES == ("flex1", "flex2", "rrr", "panda", "panda-elastic")
    assert builtin.ALLOWED == "a URDF file, package://PACKAGE/PATH, or one of flex1, flex2, rrr, panda, panda-elastic"


def test_our_own_files_are_the_packages_urdf_folder():
    from urdf_samples import URDF_DIR
    assert builtin.own_file("rrr").resolve() == (URDF_DIR / "rrr.urdf").resolve()
    assert builtin.text("flex1") == (URDF_DIR / "flex1.urdf").read_text(encoding="utf-8")
    with pytest.raises(FileNotFoundError, match=r"^arm_urdf's urdf/flex9.urdf is not installed$"):
        builtin.own_file("flex9")


def test_a_file_or_a_package_uri_names_a_file(tmp_path, monkeypatch):
    from urdf_samples import links, robot
    (tmp_path / "my_arm" / "urdf").mkdir(parents=True)
    path = tmp_path / "my_arm" / "urdf" / "arm.urdf"
    path.write_text(robot(links("a"), name="mine"))
    monkeypatch.setenv("AMENT_PREFIX_PATH", f"{tmp_path / 'nowhere'}:{tmp_path / 'prefix'}")
    (tmp_path / "prefix" / "share").mkdir(parents=True)
    (tmp_path / "prefix" / "share" / "my_arm").symlink_to(tmp_path / "my_arm")
    assert builtin.file_of(str(path)) == path
    assert builtin.file_of("package://my_arm/urdf/arm.urdf") == tmp_path / "prefix" / "share" / "my_arm" / "urdf" / \
        "arm.urdf"
    assert builtin.description("package://my_arm/urdf/arm.urdf").name == "mine"
    assert builtin.text(str(path)) == path.read_text()
    monkeypatch.setenv("HOME", str(tmp_path))
    assert builtin.file_of("~/my_arm/urdf/arm.urdf") == path
    with pytest.raises(ValueError) as caught:
        builtin.file_of("package://my_arm/urdf/other.urdf")
    assert str(caught.value) == ("package://my_arm/urdf/other.urdf: urdf: no file found for it (looked at 2 places) "
                                 f"(allowed: {builtin.ALLOWED})")
    with pytest.raises(ValueError, match=r"^my_arm: urdf: no such file \(allowed: a URDF file, "):
        builtin.file_of("my_arm")
    with pytest.raises(ValueError, match="no such file"):
        builtin.file_of(str(tmp_path / "my_arm"))       # a folder is not a file


def test_a_files_meshes_are_checked_unless_asked_not_to(tmp_path):
    from urdf_samples import robot
    path = tmp_path / "arm.urdf"
    path.write_text(robot('<link name="a"><visual><geometry><mesh filename="none.stl"/></geometry></visual></link>'))
    with pytest.raises(ValueError, match="mesh 'none.stl' not found"):
        builtin.description(str(path))
    assert builtin.description(str(path), check_meshes=False).links[0].visuals[0].geometry.uri == "none.stl"


def test_the_pandas_are_the_extras_and_their_absence_says_how_to_install_it(monkeypatch):
    calls = []

    def described(elastic, check_meshes):
        calls.append((elastic, check_meshes))
        raise FileNotFoundError("the Panda needs the example-robot-data wheel")
    monkeypatch.setattr(builtin.panda, "panda_description", described)
    monkeypatch.setattr(builtin.panda, "panda_text", lambda elastic: f"<robot elastic='{elastic}'/>")
    with pytest.raises(ValueError) as caught:
        builtin.description("panda-elastic", check_meshes=False)
    assert str(caught.value) == ("panda-elastic: urdf: the Panda needs the example-robot-data wheel (allowed: the "
                                 "extra installed: ./arm install panda)")
    with pytest.raises(ValueError):
        builtin.description("panda")
    assert calls == [(True, False), (False, True)]
    assert builtin.text("panda") == "<robot elastic='False'/>" and builtin.text("panda-elastic") == \
        "<robot elastic='True'/>"


# --- through the loop (slow: a twin run each) ---------------------------------------------------------------

@pytest.mark.parametrize("urdf, scenario, overrides, tolerance", [
    ("flex1", "flex1-step", {}, 1e-12),
    ("rrr", "rrr-square", {"case": "1a"}, 1e-12),
    ("flex2", "flex2-point", {"variant": "physical", "feedforward": "physical", "duration": 5.0}, 1e-8),
])
def test_our_arms_urdf_gives_the_hand_written_models_run(urdf, scenario, overrides, tolerance, tmp_path,
                                                         monkeypatch):
    monkeypatch.setenv("ARM_CACHE_DIR", str(tmp_path / "cache"))
    (names, q_hand, v_hand), (names_urdf, q_ours, v_ours), hand, ours = both_twins(urdf, scenario, overrides)
    assert names_urdf == names and len(ours.t) == len(hand.t) > 1000
    assert relative(q_hand, q_ours) < tolerance and relative(v_hand, v_ours) < tolerance
    assert relative(hand.current, ours.current) < tolerance
