"""What the published Table 3 itself says: the static balance of the links, and which entries break it.

At rest the links balance gravity through the springs, k_s(θM − θ) = G(θ), whatever the controller, so
with x̃5 = x̃1 and x̃7 = x̃3 the errors must satisfy e5 − e1 = G1/k_s and e7 − e3 = G2/k_s (e = x − x̃).
"""
import math

import pytest

from arm_flex2.published_tables import TABLE3, published_for
from arm_flex2 import model as fm

# Table 3 of the dissertation as printed (largest signed error over t ∈ [15, 20] s, point case), written here
# from the source and not from the stack's copy.
PRINTED = {
    "pd": (0.02022, 0.000006, 0.005444, -0.0000006, -0.01863, -0.0000006, -0.002884, 0.0000006),
    "pd_ff": (0.0202, 0.0000015, 0.005422, -0.0000006, -0.01861, -0.00000015, -0.002804, 0.0000006),
    "pid_ff": (0.01989, 0.0000001, 0.000777, 0.00000002, -0.01802, -0.00000009, -0.00162, 0.0000001),
}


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


def test_the_table_is_the_printed_one():
    assert TABLE3 == {c: {f"e{i + 1}": v for i, v in enumerate(column)} for c, column in PRINTED.items()}


POINT = {"reference": "point", "variant": "published", "gains": "published", "m2": 1.0, "L2": 0.8, "controller": "pd"}


@pytest.mark.parametrize("controller", ["pd", "pd_ff", "pid_ff"])
def test_a_run_of_table3s_case_is_set_beside_its_column(controller):
    assert published_for("flex2-point", {**POINT, "controller": controller}) is TABLE3[controller]
    assert published_for("flex2-point", {**POINT, "controller": controller, "feedforward": "published"}) \
        is TABLE3[controller]


@pytest.mark.parametrize("change", [
    {"reference": "rotating"}, {"variant": "physical"}, {"gains": "lqr"}, {"m2": 0.1}, {"L2": 0.05},
    {"feedforward": "physical"}, {"controller": "lqr"}, {"plant.m1": 1.1}])
def test_a_run_off_table3s_case_has_no_published_column(change):
    assert published_for("flex2-point", {**POINT, **change}) is None


def test_a_perturbed_arm_is_not_set_beside_table3():
    point = {"reference": "point", "variant": "published", "gains": "published", "m2": 1.0, "L2": 0.8,
             "controller": "pd"}
    assert published_for("flex2-point", point) is TABLE3["pd"]
    assert published_for("flex2-point", {**point, "plant.k_s": 450.0}) is TABLE3["pd"]   # Table 2's value
    assert published_for("flex2-point", {**point, "plant.k_s": 430.0}) is None
