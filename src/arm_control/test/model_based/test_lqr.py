"""LQR about a set point: the gains against python-control, the integral action and its anti-windup, the
feedforwards, the closed loop, and the design record."""
import json
import math

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_control.model_based import weights
from arm_control.model_based.lqr import Lqr, dlqr_gain, lqr_gain, zoh
from arm_control.model_based.protocol import reference_state
from arm_urdf.description import load, parse
from arm_urdf.model import UrdfArm
from arm_urdf.plant import UrdfPlant
from urdf_samples import URDF_DIR, joint, links, robot, transmission

FLEX1 = UrdfArm(load(URDF_DIR / "flex1.urdf"))
RRR = UrdfArm(load(URDF_DIR / "rrr.urdf"))
LIMITED = UrdfArm(load(URDF_DIR / "rrr.urdf"), overrides={f"motor{k}.current_limit": 50.0 for k in (1, 2, 3)})
Q_STAR = np.array([0.5, -0.4, 0.3])


def run(arm, law, x, x_ref, seconds, plant_arm=None, integrate=True):
    plant = UrdfPlant(plant_arm or arm, 1e-3, 1)
    for _ in range(int(seconds * 1000)):
        current = law.current(x, x_ref)
        if integrate:
            law.integrate(x, x_ref, 1e-3, current)
        x = plant.step(x, MotorLaw(current=current))
    return x, current


def test_zoh_is_the_exact_discretisation():
    A, B = np.array([[0.0, 1.0], [-4.0, 0.0]]), np.array([[0.0], [1.0]])
    Ad, Bd = zoh(A, B, 0.5)
    np.testing.assert_allclose(Ad, [[math.cos(1.0), math.sin(1.0) / 2], [-2 * math.sin(1.0), math.cos(1.0)]],
                               rtol=1e-12)
    np.testing.assert_allclose(Bd, [[(1 - math.cos(1.0)) / 4], [math.sin(1.0) / 2]], rtol=1e-12)


def test_the_default_weights_are_brysons():
    law = Lqr(RRR, Q_STAR)
    Q, R = weights.bryson(RRR)
    np.testing.assert_array_equal(law.Q, Q)
    np.testing.assert_array_equal(law.R, R)
    wide = Lqr(RRR, Q_STAR, position_fraction=0.1)
    np.testing.assert_array_equal(wide.Q, weights.bryson(RRR, 0.1)[0])
    given = Lqr(RRR, Q_STAR, Q=np.eye(6), R=2 * np.eye(3))
    np.testing.assert_array_equal(given.Q, np.eye(6))
    np.testing.assert_array_equal(given.R, 2 * np.eye(3))
    half = Lqr(RRR, Q_STAR, R=2 * np.eye(3))
    np.testing.assert_array_equal(half.Q, Q)
    np.testing.assert_array_equal(half.R, 2 * np.eye(3))


def test_the_design_point_and_the_closed_loop_poles():
    law = Lqr(RRR, Q_STAR)
    x_star, i_star = RRR.equilibrium(Q_STAR)
    np.testing.assert_array_equal(law.x_star, x_star)
    np.testing.assert_array_equal(law.i_star, i_star)
    A, B = RRR.linearise(x_star, i_star)
    np.testing.assert_allclose(np.sort_complex(law.poles), np.sort_complex(np.linalg.eigvals(A - B @ law.K)))
    assert law.poles.real.max() < 0.0 and law.Ki is None


def test_the_law_and_its_feedforwards():
    x_ref = reference_state(RRR, [0.6, -0.3, 0.2], [0.1, 0.0, -0.1])
    x = x_ref + np.linspace(-0.05, 0.05, 6)
    gravity = RRR.gravity(x_ref[0::2])
    for feedforward, expected in (("reference", gravity), ("design", RRR.equilibrium(Q_STAR)[1]),
                                  ("none", np.zeros(3))):
        law = Lqr(RRR, Q_STAR, feedforward=feedforward)
        np.testing.assert_allclose(law.feedforward_current(x_ref), expected, rtol=1e-14)
        np.testing.assert_allclose(law.current(x, x_ref), law.K @ (x_ref - x) + expected, rtol=1e-13)
    with pytest.raises(ValueError, match=r"^feedforward 'gravity' \(allowed: reference, design, none\)$"):
        Lqr(RRR, Q_STAR, feedforward="gravity")


def test_the_closed_loop_settles_on_the_set_point():
    law = Lqr(FLEX1, [1.0])
    x, current = run(FLEX1, law, np.zeros(4), reference_state(FLEX1, [1.0]), 3.0)
    np.testing.assert_allclose(x, law.x_star, atol=1e-8)
    assert current[0] == pytest.approx(law.i_star[0], abs=1e-7)


def test_integral_action_removes_the_error_of_a_wrong_model():
    heavy = UrdfArm(load(URDF_DIR / "rrr.urdf"), gravity=(0.0, 0.0, -1.2 * 9.81))
    x_ref = reference_state(RRR, Q_STAR)
    plain = Lqr(RRR, Q_STAR)
    x, _ = run(RRR, plain, x_ref, x_ref, 1.0, plant_arm=heavy)
    assert np.abs(x[0::2] - Q_STAR).max() > 1e-3
    integral = Lqr(RRR, Q_STAR, integral=True, integral_time=0.2)
    x, _ = run(RRR, integral, x_ref, x_ref, 2.5, plant_arm=heavy)
    assert np.abs(x[0::2] - Q_STAR).max() < 1e-5
    np.testing.assert_allclose(integral.integral_current(), 0.2 * integral.i_star, rtol=1e-3)


def test_the_integrals_design():
    law = Lqr(RRR, Q_STAR, integral=True, integral_time=2.0)
    assert law.Ki.shape == (3, 3) and law.K.shape == (3, 6) and law.z.shape == (3,)
    np.testing.assert_allclose(law.Q_integral, np.diag(np.diag(law.Q)[[0, 2, 4]] / 4.0), rtol=1e-15)
    A, B = RRR.linearise(*RRR.equilibrium(Q_STAR))
    A_aug = np.block([[A, np.zeros((6, 3))], [np.eye(6)[[0, 2, 4]], np.zeros((3, 3))]])
    B_aug = np.vstack([B, np.zeros((3, 3))])
    Q_aug = np.block([[law.Q, np.zeros((6, 3))], [np.zeros((3, 6)), law.Q_integral]])
    gain = lqr_gain(A_aug, B_aug, Q_aug, law.R)
    np.testing.assert_allclose(law.K, gain[:, :6], rtol=1e-10)
    np.testing.assert_allclose(law.Ki, gain[:, 6:])
    np.testing.assert_allclose(np.sort_complex(law.poles), np.sort_complex(np.linalg.eigvals(A_aug - B_aug @ gain)))
    given = Lqr(RRR, Q_STAR, integral=True, Q_integral=5.0 * np.eye(3))
    np.testing.assert_array_equal(given.Q_integral, 5.0 * np.eye(3))
    discrete = Lqr(RRR, Q_STAR, integral=True, integral_time=2.0, Ts=1e-3)
    Ad, Bd = zoh(A_aug, B_aug, 1e-3)
    np.testing.assert_allclose(discrete.Ki, dlqr_gain(Ad, Bd, Q_aug, law.R)[:, 6:], rtol=1e-9)


def test_only_driven_links_are_integrated():
    text = robot(links("a", "b", "c") + joint("j", "a", "b") + joint("k", "b", "c")
                 .replace('<axis xyz="0 1 0"/>', '<axis xyz="0 0 1"/>') + transmission("j", "m"))
    arm = UrdfArm(parse(text))
    law = Lqr(arm, [0.2, 0.0], Q=np.eye(4), R=np.eye(1), integral=True)
    assert law.Ki.shape == (1, 1)
    x_ref, x = np.array([0.3, 0.0, 0.5, 0.0]), np.array([0.1, 0.0, 0.0, 0.0])
    law.integrate(x, x_ref, 0.5)
    np.testing.assert_allclose(law.z, [0.1])


def test_integration_and_its_conditional_anti_windup():
    law = Lqr(LIMITED, Q_STAR, integral=True)
    x_ref = reference_state(LIMITED, Q_STAR)
    x = x_ref - np.array([0.01, 0, 0.02, 0, -0.03, 0])
    law.integrate(x, x_ref, 0.1)
    np.testing.assert_allclose(law.z, [0.001, 0.002, -0.003], rtol=1e-12)
    growth = law.Ki @ (np.array([0.01, 0.02, -0.03]) * 0.1)
    pushing = np.where(np.arange(3) == 0, 50.0 * np.sign(growth[0]), 0.0)
    law.integrate(x, x_ref, 0.1, pushing)                   # motor 1 at its limit, pushed further: frozen
    np.testing.assert_allclose(law.z, [0.001, 0.002, -0.003], rtol=1e-12)
    law.integrate(x, x_ref, 0.1, -pushing)                  # at the limit, pulled back: integrates
    np.testing.assert_allclose(law.z, [0.002, 0.004, -0.006], rtol=1e-12)
    law.integrate(x, x_ref, 0.1, 0.999 * pushing)           # below the limit: integrates
    np.testing.assert_allclose(law.z, [0.003, 0.006, -0.009], rtol=1e-12)
    law.integrate(x, x_ref, 0.1, np.full(3, 1e9))           # an unlimited drive never winds down here
    law.reset()
    np.testing.assert_array_equal(law.z, np.zeros(3))
    np.testing.assert_allclose(law.integral_current(), np.zeros(3))
    unlimited = Lqr(RRR, Q_STAR, integral=True)
    unlimited.integrate(x, x_ref, 0.1, np.full(3, 1e9))
    np.testing.assert_allclose(unlimited.z, [0.001, 0.002, -0.003], rtol=1e-12)
    np.testing.assert_allclose(unlimited.current(x, x_ref), unlimited.K @ (x_ref - x) + unlimited.Ki @ unlimited.z
                               + RRR.gravity(Q_STAR), rtol=1e-12)


def test_without_integral_integrate_does_nothing():
    law = Lqr(RRR, Q_STAR)
    law.integrate(np.zeros(6), np.ones(6), 1.0)
    assert law.z.shape == (0,)
    np.testing.assert_array_equal(law.integral_current(), np.zeros(3))


def test_an_unstabilisable_set_point_is_refused():
    """A passive joint on its own branch, turning about the vertical: no motor reaches it."""
    text = robot(links("a", "b", "c") + joint("j", "a", "b") + joint("k", "a", "c")
                 .replace('<axis xyz="0 1 0"/>', '<axis xyz="0 0 1"/>') + transmission("j", "m"))
    arm = UrdfArm(parse(text))
    with pytest.raises(ValueError) as caught:
        Lqr(arm, [0.2, 0.0], Q=np.eye(4), R=np.eye(1))
    message = str(caught.value)
    assert message.startswith("the LQR design has no stabilising solution (") and "\n" not in message
    assert message.endswith("(allowed: a set point and weights whose linearisation is stabilisable)")


def test_the_design_record():
    law = Lqr(RRR, Q_STAR, integral=True, Ts=1e-3)
    record = law.record()
    assert json.loads(json.dumps(record, allow_nan=False)) == record
    assert record["law"] == "lqr" and record["motors"] == ["motor1", "motor2", "motor3"]
    assert record["K"] == law.K.tolist() and record["Ki"] == law.Ki.tolist()
    assert record["Q"] == np.diag(law.Q).tolist() and record["R"] == np.diag(law.R).tolist()
    assert record["Q_integral"] == np.diag(law.Q_integral).tolist()
    assert record["x_star"] == law.x_star.tolist() and record["i_star"] == law.i_star.tolist()
    assert record["Ts"] == 1e-3 and record["feedforward"] == "reference" and record["weights"] == "bryson"
    assert record["integral_time"] == 1.0 and record["position_fraction"] == 0.01
    poles = sorted(law.poles, key=lambda p: (p.real, p.imag))
    assert record["poles"] == [[p.real, p.imag] for p in poles]
    assert record["slowest_pole"] == max(p.real for p in poles) and record["fastest_pole"] == poles[0].real
    A, B = RRR.linearise(*RRR.equilibrium(Q_STAR))
    A_aug = np.block([[A, np.zeros((6, 3))], [np.eye(6)[[0, 2, 4]], np.zeros((3, 3))]])
    Ad, Bd = zoh(A_aug, np.vstack([B, np.zeros((3, 3))]), 1e-3)
    z = np.linalg.eigvals(Ad - Bd @ np.hstack([law.K, law.Ki]))
    np.testing.assert_allclose(np.sort_complex(np.exp(law.poles * 1e-3)), np.sort_complex(z), rtol=1e-9)
    assert np.abs(z).max() < 1.0
    coupled = np.eye(6) + 0.1 * (np.eye(6, k=1) + np.eye(6, k=-1))
    plain = Lqr(RRR, Q_STAR, Q=coupled, R=np.eye(3)).record()
    assert plain["Ki"] is None and plain["Q_integral"] is None and plain["integral_time"] is None
    assert plain["Q"] == coupled.tolist() and plain["weights"] == "given"
    assert plain["Ts"] is None


def test_the_gains_are_python_controls():
    """Last in the file: python-control costs seconds to import."""
    import control
    law = Lqr(FLEX1, [0.7])
    A, B = FLEX1.linearise(*FLEX1.equilibrium([0.7]))
    K, _, poles = control.lqr(A, B, law.Q, law.R)
    np.testing.assert_allclose(law.K, K, rtol=1e-8)
    np.testing.assert_allclose(np.sort_complex(law.poles), np.sort_complex(poles), rtol=1e-8)
    Ad, Bd = zoh(A, B, 1e-2)
    Kd, _, _ = control.dlqr(Ad, Bd, law.Q, law.R)
    np.testing.assert_allclose(Lqr(FLEX1, [0.7], Ts=1e-2).K, Kd, rtol=1e-8)
    np.testing.assert_allclose(dlqr_gain(Ad, Bd, law.Q, law.R), Kd, rtol=1e-8)
    np.testing.assert_allclose(lqr_gain(A, B, law.Q, law.R), K, rtol=1e-8)
