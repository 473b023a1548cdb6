"""The plant protocol on a URDF arm: RK4 sub-steps with the currents held, the measurement's efforts, and flex1
stepped through the URDF path against flex1's own plant."""
import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_flex1.model import Flex1Params
from arm_flex1.plant import Flex1Plant
from arm_urdf.description import load, parse
from arm_urdf.model import UrdfArm
from arm_urdf.plant import UrdfPlant
from urdf_samples import MIXED, URDF_DIR

ARM = UrdfArm(parse(MIXED))
RNG = np.random.default_rng(3)


def rk4(f, x, h, n):
    for _ in range(n):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def test_the_protocols_names_and_mode():
    plant = UrdfPlant(ARM, 1e-3, 10)
    assert plant.joint_names == ARM.joint_names and plant.motor_names == ARM.motor_names
    assert plant.supports_policy is False
    assert (plant.substeps, plant.h) == (10, pytest.approx(1e-4, rel=1e-15))


def test_the_initial_state_defaults_to_rest_at_zero_and_is_a_copy():
    plant = UrdfPlant(ARM, 1e-3, 10)
    np.testing.assert_array_equal(plant.initial_state(), np.zeros(12))
    x0 = RNG.uniform(-1, 1, 12)
    plant = UrdfPlant(ARM, 1e-3, 10, x0)
    first = plant.initial_state()
    np.testing.assert_array_equal(first, x0)
    first[0] = 99.0
    assert plant.initial_state()[0] == x0[0]


@pytest.mark.parametrize("period, substeps, x0, message", [
    (0.0, 10, None, "period must be > 0 s and substeps >= 1, got 0.0 and 10"),
    (1e-3, 0, None, "period must be > 0 s and substeps >= 1, got 0.001 and 0"),
    (1e-3, 1, np.zeros(11), "x0 must hold 12 values (position, velocity per joint), got 11"),
])
def test_bad_settings_are_refused(period, substeps, x0, message):
    with pytest.raises(ValueError) as caught:
        UrdfPlant(ARM, period, substeps, x0)
    assert str(caught.value) == message


def test_a_step_is_rk4_on_equal_sub_steps_with_the_currents_held():
    x, i = RNG.uniform(-1, 1, 12), np.array([1.0, -0.5, 0.2])
    law = MotorLaw(current=i)
    for substeps in (1, 7):
        stepped = UrdfPlant(ARM, 2e-3, substeps).step(x, law)
        np.testing.assert_allclose(stepped, rk4(lambda s: ARM.derivative(s, i), x, 2e-3 / substeps, substeps),
                                   rtol=1e-13, atol=1e-13)
    assert np.abs(UrdfPlant(ARM, 2e-3, 1).step(x, law) - UrdfPlant(ARM, 2e-3, 7).step(x, law)).max() > 1e-9


def test_sub_steps_converge_on_the_exact_motion():
    from scipy.integrate import solve_ivp
    x, i = RNG.uniform(-1, 1, 12), np.array([1.0, -0.5, 0.2])
    exact = solve_ivp(lambda t, s: ARM.derivative(s, i), (0.0, 1e-2), x, method="DOP853", rtol=1e-12,
                      atol=1e-12).y[:, -1]
    stepped = x
    plant, law = UrdfPlant(ARM, 1e-3, 10), MotorLaw(current=i)
    for _ in range(10):
        stepped = plant.step(stepped, law)
    np.testing.assert_allclose(stepped, exact, rtol=1e-8, atol=1e-9)


def test_the_measurement_reports_each_joints_effort():
    x, i = RNG.uniform(-1, 1, 12), np.array([1.0, -0.5, 0.2])
    positions, velocities, efforts = UrdfPlant(ARM, 1e-3, 1).measure(x, i)
    np.testing.assert_array_equal(positions, x[0::2])
    np.testing.assert_array_equal(velocities, x[1::2])
    spring = ARM.spring_torque(x)
    expected = [2.5 * 1.0, spring[0], 0.0, spring[1], 3.2 * -0.5, 0.2 * 0.2]
    np.testing.assert_allclose(efforts, expected, rtol=1e-15)


def test_a_rigid_arm_measures_its_motor_torques():
    arm = UrdfArm(load(URDF_DIR / "rrr.urdf"))
    _, _, efforts = UrdfPlant(arm, 1e-3, 1).measure(np.zeros(6), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(efforts, [1.0, 2.0, 3.0])


def test_flex1_through_the_urdf_steps_as_flex1s_own_plant():
    arm = UrdfArm(load(URDF_DIR / "flex1.urdf"))
    ours, theirs = UrdfPlant(arm, 1e-3, 10), Flex1Plant(Flex1Params(), 1e-3, 10)
    x = y = np.array([0.3, 0.0, 0.2, 0.0])
    for k in range(1000):
        law = MotorLaw(current=np.array([np.sin(0.01 * k)]))
        x, y = ours.step(x, law), theirs.step(y, law)
    assert np.max(np.abs(x - y)) < 1e-11 * np.max(np.abs(y))
    _, _, effort = ours.measure(x, [0.5])
    _, _, effort_theirs = theirs.measure(y, [0.5])
    np.testing.assert_allclose(effort, effort_theirs, rtol=1e-10)


# --- the integrator, its choice, and the plant of a node's parameters --------------------------------------------

FLEX1_URDF = UrdfArm(load(URDF_DIR / "flex1.urdf"))
FLEX2_URDF = UrdfArm(load(URDF_DIR / "flex2.urdf"), gravity=(0.0, 0.0, -9.8))


def fastest_mode_of_flex1() -> float:
    """|λ|max of flex1 hanging at rest, from its hand-written linearisation (the plant's own is Pinocchio's)."""
    from arm_flex1.model import linearise
    return float(np.max(np.abs(np.linalg.eigvals(linearise(Flex1Params(), 0.0)[0]))))


def test_an_unknown_integrator_is_named_with_the_allowed_ones():
    with pytest.raises(ValueError) as caught:
        UrdfPlant(ARM, 1e-3, 1, integrator="euler")
    assert str(caught.value) == "integrator 'euler' (allowed: auto, rk4, exponential)"


def test_auto_takes_the_exponential_stepper_beyond_rk4s_reach():
    """|λ| h above 2 (RK4 is stable to 2.785 on the negative real axis): exponential; below, rk4."""
    fastest = fastest_mode_of_flex1()
    for product, chosen in ((1.5, "rk4"), (2.5, "exponential")):
        plant = UrdfPlant(FLEX1_URDF, product / fastest, 1, integrator="auto")
        assert plant.integrator == chosen
        assert (plant.stepper is not None) == (chosen == "exponential")
    forced = UrdfPlant(FLEX1_URDF, 2.5 / fastest, 1, integrator="rk4")
    assert forced.integrator == "rk4" and forced.stepper is None


def test_the_exponential_stepper_follows_the_exact_motion():
    from scipy.integrate import solve_ivp
    x, i = np.array([0.3, 0.5, 0.2, -0.4]), np.array([0.7])
    plant = UrdfPlant(FLEX1_URDF, 1e-3, 10, integrator="exponential")
    assert plant.statistics() == {"jacobian_updates": 0}
    stepped = x
    for _ in range(20):
        stepped = plant.step(stepped, MotorLaw(current=i))
    exact = solve_ivp(lambda t, s: FLEX1_URDF.derivative(s, i), (0.0, 2e-2), x, method="DOP853", rtol=1e-12,
                      atol=1e-12).y[:, -1]
    np.testing.assert_allclose(stepped, exact, rtol=1e-8, atol=1e-9)
    assert plant.statistics()["jacobian_updates"] >= 1
    assert UrdfPlant(FLEX1_URDF, 1e-3, 10, integrator="rk4").statistics() == {}


def test_a_policy_runs_only_where_every_motor_drives_a_spring_exponentially():
    assert UrdfPlant(FLEX2_URDF, 1e-3, 10, integrator="exponential").supports_policy is True
    assert UrdfPlant(FLEX2_URDF, 1e-3, 10, integrator="rk4").supports_policy is False
    assert UrdfPlant(ARM, 1e-3, 10, integrator="exponential").supports_policy is False   # m1 is rigid


def test_the_sims_start_from_its_parameters():
    from arm_urdf.plant import initial_state
    x0 = np.array([0.3, -0.1, 0.25, 0.2])
    np.testing.assert_array_equal(initial_state(FLEX1_URDF, {"x0": list(x0), "q0": [0.5]}), x0)
    np.testing.assert_array_equal(initial_state(FLEX1_URDF, {"x0": [], "q0": [0.5]}), [0.5, 0.0, 0.5, 0.0])
    np.testing.assert_array_equal(initial_state(FLEX1_URDF, {}), np.zeros(4))
    with pytest.raises(ValueError) as caught:
        initial_state(FLEX1_URDF, {"q0": [0.1, 0.2]})
    assert str(caught.value) == "parameter 'q0' = [0.1, 0.2] is invalid: allowed 1 link positions (link) or []"
    with pytest.raises(ValueError, match=r"allowed 4 link positions \(j1, j2, j3, j4\) or \[\]$"):
        initial_state(ARM, {"q0": [0.1]})


def test_the_plant_of_a_nodes_parameters():
    from arm_urdf.plant import plant_from_config
    plant = plant_from_config({"urdf": "flex1", "Ts": 2e-3, "substeps": 4, "q0": [0.4]})
    assert (plant.substeps, plant.h, plant.integrator) == (4, pytest.approx(5e-4, rel=1e-15), "rk4")
    np.testing.assert_array_equal(plant.initial_state(), [0.4, 0.0, 0.4, 0.0])
    np.testing.assert_allclose(plant.arm.torque_per_current, FLEX1_URDF.torque_per_current, rtol=1e-15)
    stiff = plant_from_config({"urdf": "flex2", "Ts": 1e-3, "substeps": 10, "g": 9.8})
    assert stiff.integrator == "exponential"   # its rotor mode near −2.5e6 /s, far beyond RK4 at 1e-4 s
    assert plant_from_config({"urdf": "flex2", "Ts": 1e-3, "substeps": 10, "integrator": "rk4"}).integrator == "rk4"


@pytest.mark.parametrize("ratio, substeps", [(0.5, 1), (4.0, 4), (4.0 + 5e-10, 4), (4.0 + 1.5e-9, 5), (4.3, 5)])
def test_substeps_from_the_longest_substep(ratio, substeps):
    """ceil(Ts / max_substep), forgiving a rounding of 1e-9 (a period of exactly 4 sub-steps stays 4)."""
    from arm_urdf.plant import substeps_of
    assert substeps_of({"Ts": 1e-3, "max_substep": 1e-3 / ratio}) == substeps
    assert substeps_of({"Ts": 1e-3, "max_substep": 1e-3 / ratio, "substeps": 7}) == 7
