"""What an arm looks like (arm_common.arm_figure): its points, its reach, the planar chains the arms draw, and
the figure every registered system's geometry gives; plain numpy, no DDS."""
import math

import numpy as np
import pytest

from arm_common import system
from arm_common.arm_figure import ArmFigure, Shape, planar_chain


def figure(name, positions, **config):
    s = system.get(name)
    from arm_sim.parameters import sim_schema
    from arm_common.parameters import validate
    c = validate(sim_schema(name), {"system": name, **config})
    return s.figure_function(c)(positions)


def test_every_registered_system_has_a_geometry_that_draws_its_joints():
    for name, s in system.registry().items():   # a system without joints of its own draws the URDF it is given
        config = {} if s.joint_names else {"urdf": "rrr"}
        f = figure(name, np.zeros(len(s.joint_names) or 3), **config)
        assert f.chain.shape[1] == 3 and len(f.chain) >= 2 and len(f.motors) >= 1, name
        assert np.all(np.isfinite(f.chain)), name


def test_flex2_upright_at_zero_and_folded_by_theta2():
    f = figure("flex2", [0.0, 0.0, 0.0, 0.0], L1=0.8, L2=0.5)
    np.testing.assert_allclose(f.chain, [[0, 0, 0], [0, 0, 0.8], [0, 0, 1.3]], atol=1e-12)
    f = figure("flex2", [math.pi / 2, math.pi / 2, math.pi / 2, 0.0], L1=0.8, L2=0.5)
    np.testing.assert_allclose(f.chain[1], [0.8, 0, 0], atol=1e-12)      # link 1 horizontal
    np.testing.assert_allclose(f.chain[2], [0.8, 0, -0.5], atol=1e-12)   # link 2 relative: pointing down
    np.testing.assert_allclose(f.motors, f.chain[:2])
    # the rotor marks follow the motor angles, not the links: motor 2 at 0 lies along link 1
    np.testing.assert_allclose(f.rotor_marks[0] / np.linalg.norm(f.rotor_marks[0]), [1, 0, 0], atol=1e-12)
    d = f.rotor_marks[1] - f.chain[1]
    np.testing.assert_allclose(d / np.linalg.norm(d), [1, 0, 0], atol=1e-12)


def test_rrr_tip_is_the_models_forward_kinematics():
    from arm_rrr.model import RrrParams, forward_kinematics
    q = np.array([0.3, -0.7, 1.1])
    lengths = (1.0, 0.8, 0.5)
    f = figure("rrr", q, lengths=list(lengths))
    x, y, _ = forward_kinematics(q, RrrParams(lengths=lengths))
    np.testing.assert_allclose(f.chain[-1], [x, 0.0, y], atol=1e-12)
    phi = np.cumsum(q)
    np.testing.assert_allclose(f.chain[1], [math.cos(phi[0]), 0.0, math.sin(phi[0])], atol=1e-12)


def test_rpp_cylindrical_coordinates():
    from arm_rpp.geometry import BASE_HEIGHT
    f = figure("rpp", [math.pi / 2, 0.2, 0.5])
    np.testing.assert_allclose(f.chain[-1], [0.0, 0.5, BASE_HEIGHT + 0.2], atol=1e-12)
    # Under LQR the sim's /joint_states carries the design models' auxiliary states after the joints.
    with_aux = figure("rpp", [math.pi / 2, 0.2, 0.5, 7.0, -3.0])
    np.testing.assert_array_equal(with_aux.chain, f.chain)


def test_flex1_hangs_down_at_zero():
    f = figure("flex1", [0.0, 0.0], L=0.3)
    np.testing.assert_allclose(f.chain[-1], [0, 0, -0.6], atol=1e-12)


def test_planar_chain_and_reach():
    chain = planar_chain((1.0, 1.0), (0.0, math.pi / 2))
    np.testing.assert_allclose(chain, [[0, 0, 0], [1, 0, 0], [1, 0, 1]], atol=1e-12)
    assert ArmFigure(chain, chain[:1]).reach == pytest.approx(math.sqrt(2))


def test_an_upright_chain_measures_its_angles_from_the_vertical():
    chain = planar_chain((2.0, 1.0), (0.0, math.pi / 2), up=True)    # upright, then horizontal along x
    np.testing.assert_allclose(chain, [[0, 0, 0], [0, 0, 2], [1, 0, 2]], atol=1e-12)
    assert chain.shape == (3, 3)


def test_a_single_link_may_be_given_as_scalars():
    np.testing.assert_allclose(planar_chain(2.0, math.pi / 2), [[0, 0, 0], [0, 0, 2]], atol=1e-12)
    np.testing.assert_allclose(planar_chain(2.0, 0.0, up=True), [[0, 0, 0], [0, 0, 2]], atol=1e-12)


def test_a_figure_is_immutable():
    f = ArmFigure([[0, 0, 0], [1, 0, 0]], [[0, 0, 0]])
    with pytest.raises(AttributeError):
        f.chain = np.zeros((2, 3))


def test_points_given_flat_become_rows_of_three_and_no_rotor_marks_stay_none():
    f = ArmFigure([0, 0, 0, 3, 0, 4], [[0, 0, 0]])
    assert f.chain.shape == (2, 3) and f.chain.dtype == float and f.motors.shape == (1, 3)
    assert f.rotor_marks is None and f.reach == 5.0


def test_the_reach_counts_the_motors_and_the_rotor_marks_too():
    chain = [[0, 0, 0], [1, 0, 0]]
    assert ArmFigure(chain, [[0, 0, 2]]).reach == 2.0
    assert ArmFigure(chain, [[0, 0, 0]], [[0, -3, 0]]).reach == 3.0
    assert ArmFigure(chain, np.zeros((0, 3))).reach == 1.0          # an empty part has no reach


def test_a_figure_has_no_solids_unless_given_and_then_draws_its_whole_chain():
    f = ArmFigure([[0, 0, 0], [1, 0, 0]], [[0, 0, 0]])
    assert f.shapes == () and f.sticks is None
    solid = Shape("box", (0.5, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), (1.0, 0.1, 0.1))
    assert solid.color is None and solid.mesh == ""                  # no colour of its own, not a mesh
    f = ArmFigure([[0, 0, 0], [1, 0, 0]], [[0, 0, 0]], shapes=(solid,), sticks=())
    assert f.shapes == (solid,) and f.sticks == () and f.reach == 1.0   # the solids do not size the view


def test_a_solid_is_immutable_and_the_figures_fields_are_the_types_they_declare():
    import dataclasses
    import typing
    solid = Shape("sphere", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), (0.1, 0.1, 0.1))
    with pytest.raises(dataclasses.FrozenInstanceError):
        solid.kind = "box"
    hints = typing.get_type_hints(Shape)
    assert hints["color"] == tuple[float, float, float, float] | None and hints["mesh"] is str
    hints = typing.get_type_hints(ArmFigure)
    assert hints["rotor_marks"] == np.ndarray | None and hints["sticks"] == tuple[int, ...] | None
    assert hints["shapes"] == tuple[Shape, ...]
