"""The stiff stepper's fast paths (arm_sim.stiff_step: its drift test and its precomputed reference) compute the
same doubles as the definitions they shortcut, on flex2's model, so a lockstep recording stays what it was bit
for bit."""
import math

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_flex2 import gains as fg
from arm_flex2.references import reference
from arm_flex2 import model as fm
from arm_sim.stiff_step import ExponentialStepper

RNG = np.random.default_rng(13)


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
