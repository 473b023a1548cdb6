"""The divergence check the sim node and the twin share (arm_sim.divergence)."""
import math

import numpy as np

from arm_sim.divergence import DivergenceCheck


def test_a_state_diverged_when_any_component_passes_the_limit_or_is_not_finite():
    check = DivergenceCheck(limit=10.0)
    assert not check.diverged(np.array([0.0, -10.0, 10.0]))          # the limit itself is still bounded
    assert check.diverged(np.array([0.0, -10.5]))
    assert check.diverged(np.array([math.nan, 0.0]))
    assert check.diverged(np.array([0.0, -math.inf]))


def test_the_default_limit_and_the_message():
    assert DivergenceCheck().limit == 1e4
    assert DivergenceCheck(1e4).describe(0.0125) == "diverged at t=0.012500 s (|x| > 10000 or not finite)"
