"""The simulator's fast paths compute the same doubles as the definitions they shortcut (the model's shared
products of parameters, the Jacobian's shifted states built at once, the stepper's drift test and its
precomputed reference), so a lockstep recording stays what it was bit for bit."""
import math

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_control.flex2 import gains as fg
from arm_control.flex2.references import reference
from arm_models.flex2 import model as fm
from arm_sim.stiff_step import ExponentialStepper

RNG = np.random.default_rng(13)


def states(n=20):
    return [RNG.normal(size=8) * np.array([2, 20, 2, 20, 2, 50, 2, 50]) for _ in range(n)]


def column_jacobian(p, x, eps=1e-7):
    """∂f/∂x by central differences, one column at a time, as the model's docstring defines it."""
    A = np.empty((8, 8))
    for j in range(8):
        dx = np.zeros(8)
        dx[j] = eps * max(1.0, abs(x[j]))
        A[:, j] = (fm.derivative(p, x + dx, np.zeros(2)) - fm.derivative(p, x - dx, np.zeros(2))) / (2 * dx[j])
    return A


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_the_jacobian_equals_its_column_by_column_definition_bit_for_bit(variant):
    p = fm.Flex2Params(variant=variant, m2=0.1, L2=0.05)
    for x in states():
        assert np.array_equal(fm.jacobian(p, x), column_jacobian(p, x))


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_the_derivative_of_a_model_is_one_function_per_model(variant):
    p = fm.Flex2Params(variant=variant)
    assert fm.derivative_function(p) is fm.derivative_function(fm.Flex2Params(variant=variant))
    other = fm.derivative_function(p.with_(k_s=480.0))
    x, U = states(1)[0], np.array([3.0, -2.0])
    assert not np.array_equal(other(x, U), fm.derivative(p, x, U))   # a changed model is not served from cache


def test_the_drift_test_agrees_with_the_infinity_norm_around_the_tolerance():
    tolerance = 1e-3
    stepper = ExponentialStepper(lambda x, U: x, lambda x: np.zeros((8, 8)), np.zeros((8, 2)), 1e-3, 10,
                                 refresh_tolerance=tolerance)
    stepper._cache_point = point = RNG.normal(size=8)
    for scale in (0.1, 0.49, 0.5, 0.51, 0.99, 1.0, 1.01, 2.0, 100.0):
        for _ in range(50):
            d = RNG.normal(size=8)
            d *= scale * tolerance / np.abs(d).max()     # |d|∞ = scale · tolerance
            x = point + d
            assert stepper._drifted(x) == (np.abs(x - point).max() > tolerance)
    nan = point.copy()
    nan[3] = math.nan
    assert stepper._drifted(nan) == (np.abs(nan - point).max() > tolerance)   # a NaN never refreshes by drift


def flex2_stepper(p, substeps=10):
    return ExponentialStepper(fm.derivative_function(p), lambda x: fm.jacobian(p, x), fm.input_matrix(p),
                              1e-3, substeps)


@pytest.mark.parametrize("kind", ("point", "rotating"))
def test_an_unlimited_law_steps_as_the_law_evaluating_itself(kind):
    """A limit far beyond any current takes the general path (the law's own current_at at every sub-step);
    an infinite one the precomputed references: both give the same doubles."""
    p = fm.Flex2Params()
    K = fg.PUBLISHED_K
    fast, general = flex2_stepper(p), flex2_stepper(p)
    x_fast = x_general = np.zeros(8)
    for k in range(60):
        x_ref, rate = reference(kind, k * 1e-3)
        law = MotorLaw(current=np.array([0.5, -0.25]), gain=K, reference=x_ref, reference_rate=rate)
        x_fast = fast.step(x_fast, law)
        x_general = general.step(x_general, MotorLaw(current=law.current, gain=K, reference=x_ref,
                                                     reference_rate=rate, current_limit=1e300))
        assert np.array_equal(x_fast, x_general)
    assert fast.jacobian_updates == general.jacobian_updates > 1
