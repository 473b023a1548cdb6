"""What the published Table 3 itself says: the static balance of the links, and which entries break it.

At rest the links balance gravity through the springs, k_s(θM − θ) = G(θ), whatever the controller, so
with x̃5 = x̃1 and x̃7 = x̃3 the errors must satisfy e5 − e1 = G1/k_s and e7 − e3 = G2/k_s (e = x − x̃).
"""
import math

import pytest

from arm_analysis.flex2.published import TABLE3
from arm_models.flex2 import model as fm


def balance_residuals(column):
    p = fm.Flex2Params(variant="published")
    th1 = math.pi / 3 + column["e1"]
    th2 = math.pi / 2 + column["e3"]
    G = fm.gravity(p, th1, th2)
    return (column["e5"] - column["e1"] - G[0] / p.k_s, column["e7"] - column["e3"] - G[1] / p.k_s)


@pytest.mark.parametrize("controller", ["pd", "pd_ff"])
def test_pd_columns_satisfy_the_static_balance(controller):
    r1, r2 = balance_residuals(TABLE3[controller])
    assert abs(r1) < 2e-4 and abs(r2) < 2e-4


def test_pid_ff_column_violates_it_in_e5_and_e7():
    # e7's miss is one digit (a likely transcription); e5's repeats in the rotating tables, cause not identified.
    r1, r2 = balance_residuals(TABLE3["pid_ff"])
    assert r1 == pytest.approx(0.0010, abs=2e-4)
    assert r2 == pytest.approx(0.0060, abs=2e-4)
