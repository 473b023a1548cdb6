"""The readings of flex2's integral action (issue 15): each changes only what it names, the as-run one is the
stack's, and no reading that acts through the motor currents can give Table 3's pid_ff e5 with its e1."""
import math

import numpy as np
import pytest

from arm_analysis.flex2 import integral_readings as ir
from arm_analysis.flex2.analysis import windowed_extremes
from arm_analysis.flex2.published import TABLE3
from arm_common.motor_law import MotorLaw
from arm_common.scenarios import load
from arm_common.system import simulate
from arm_control.flex2 import gains
from arm_control.flex2.references import reference
from arm_models.flex2 import model as fm

P = fm.Flex2Params(variant="published")
A, B = gains.operating_linearisation(P)
K = gains.orient_gain(gains.PUBLISHED_K, A, B)
KI = gains.integral_gain(K, A, B)


@pytest.mark.parametrize("scenario, controller", [("flex2-point", "pid_ff"), ("flex2-rotating", "pid_ff"),
                                                  ("flex2-point", "pd_ff")])
def test_the_as_run_reading_is_the_stack_bit_for_bit(scenario, controller):
    settings = load(scenario).with_overrides({"controller": controller, "duration": 0.005}).settings
    twin, run = simulate("flex2", settings), ir.run_reading(ir.AS_RUN, settings)
    assert np.array_equal(run.x, twin.x) and np.array_equal(run.x_ref, twin.extra["x_ref"])


def test_integral_matrices_change_only_what_the_reading_names():
    as_run = ir.integral_matrix(ir.AS_RUN, K, A, B)
    assert np.array_equal(as_run, -gains.PUBLISHED_KI)          # the stable sign for the published variant
    assert np.array_equal(ir.integral_matrix(ir.BY_NAME["printed_sign"], K, A, B), gains.PUBLISHED_KI)
    flipped = ir.integral_matrix(ir.BY_NAME["flip_e5"], K, A, B)
    assert np.array_equal(flipped[:, [0, 1, 3]], as_run[:, [0, 1, 3]]) and np.array_equal(flipped[:, 2], -as_run[:, 2])
    assert np.allclose(ir.integral_matrix(ir.BY_NAME["per_degree"], K, A, B), as_run * math.pi / 180)
    assert np.array_equal(ir.integral_matrix(ir.BY_NAME["rows_swapped"], K, A, B), as_run[::-1])


def _integrate(reading, samples, Ts=0.1, Ki=np.eye(2, 4)):
    """z after feeding the sampled errors (x̃ − x)_{1,3,5,7} = samples[k] at t = k·Ts."""
    law = ir.ReadingLaw(reading, np.zeros((2, 8)), Ki, P, Ts)
    x_ref = np.zeros(8)
    held = []
    for k, s in enumerate(samples):
        x = np.zeros(8)
        x[ir.POSITIONS] = -np.asarray(s, dtype=float)
        held.append(law.step(k * Ts, x, x_ref, np.zeros(8)).current)
    return law.z, held


def test_sampled_integrals_are_the_left_sum_the_right_sum_and_the_trapezoid():
    samples = [[1.0, 0, 0, 0], [3.0, 0, 0, 0], [5.0, 0, 0, 0]]
    z, held = _integrate(ir.AS_RUN, samples)
    assert z[0] == pytest.approx(0.9) and [h[0] for h in held] == pytest.approx([0.0, 0.1, 0.4])
    z, held = _integrate(ir.BY_NAME["right_sum"], samples)
    assert [h[0] for h in held] == pytest.approx([0.1, 0.4, 0.9])
    z, held = _integrate(ir.BY_NAME["trapezoid"], samples)
    assert [h[0] for h in held] == pytest.approx([0.0, 0.2, 0.6])


def test_a_late_start_and_a_limit_hold_the_integral():
    late = ir.Reading("late", "", "", start=0.25)
    z, held = _integrate(late, [[1.0, 0, 0, 0]] * 5)
    assert [h[0] for h in held] == pytest.approx([0.0, 0.0, 0.0, 0.0, 0.1])
    limited = ir.Reading("limited", "", "", limit=0.15)
    z, held = _integrate(limited, [[1.0, 0, 0, 0]] * 5)
    assert max(h[0] for h in held) == pytest.approx(0.15) and z[0] == pytest.approx(0.2)   # no wind-up past it


def test_the_exact_integral_of_a_constant_error_over_a_step_is_Ts_times_it():
    rest = ir.rest_errors(P)                                    # pd_ff at rest: the state does not move
    x_ref, _ = reference("point", 0.0)
    y = np.zeros(13)
    y[ir.POSITIONS] = x_ref[ir.POSITIONS] + [rest[e] for e in ("e1", "e3", "e5", "e7")]
    plant = ir.ExactIntegralPlant(P, "point", 1e-3, 10)
    after = plant.step(y, MotorLaw(current=rest["U"]))
    assert np.allclose(after[:8], y[:8], atol=1e-10)
    assert np.allclose(after[8:12], 1e-3 * (x_ref[ir.POSITIONS] - y[ir.POSITIONS]), rtol=1e-6)
    assert after[12] == pytest.approx(1e-3)


def test_the_as_run_rest_state_is_tables_3_pid_ff_e1_e3_and_its_e5_is_off_by_the_balance():
    rest = ir.rest_errors(P, KI)
    published = TABLE3["pid_ff"]
    assert rest["e1"] == pytest.approx(published["e1"], rel=2e-3)
    assert rest["e3"] == pytest.approx(published["e3"], rel=2e-3)
    assert rest["e5"] - published["e5"] == pytest.approx(-0.0010, abs=5e-5)


@pytest.mark.parametrize("scale", [0.0, 0.5, 1.0, -1.0, 3.0])
def test_whatever_current_the_integral_holds_the_links_fix_e5_minus_e1(scale):
    """At rest the link rows of the model balance gravity through the spring: e5 − e1 = G1(x)/k_s for any
    motor current, so no integral reading moves e5 apart from e1 (the published pair is 0.0010 off it)."""
    rest = ir.rest_errors(P, integral_current=scale * ir.rest_integral_current(P))
    x_ref, _ = reference("point", 0.0)
    G = fm.gravity(P, x_ref[0] + rest["e1"], x_ref[2] + rest["e3"])
    assert rest["e5"] - rest["e1"] == pytest.approx(G[0] / P.k_s, abs=1e-9)
    assert rest["e7"] - rest["e3"] == pytest.approx(G[1] / P.k_s, abs=1e-9)


def test_window_statistics():
    t = np.linspace(14.0, 20.0, 7)
    e = np.zeros((7, 8))
    e[:, 0] = [9, 1, 2, 3, 4, -5, 0.5]
    e[:, 4] = [9, -3, -1, -4, -2, -1, -1]
    v = {s: ir.window_statistic(t, e, s) for s in ir.STATISTICS}
    assert v["max_abs"]["e1"] == windowed_extremes(t, e, (15, 20))["e1"]["signed"] == -5
    assert (v["max"]["e1"], v["min"]["e5"], v["final"]["e5"]) == (4, -4, -1)
    assert v["mean"]["e5"] == pytest.approx(-2.0)
    assert v["at_largest_norm"]["e1"] == -5 and v["at_largest_norm"]["e5"] == -1


def test_an_error_bound_ends_only_a_run_that_has_left_the_reference_after_its_transient():
    bound = ir.ErrorBound(ir.DivergenceCheck(1e4), "point", 1.0, bound=1.0, after=5.0)
    far = np.zeros(8)                                           # 1.57 rad from x̃3 = π/2
    assert [bound.diverged(far) for _ in range(6)] == [False] * 5 + [True]
    near, _ = reference("point", 0.0)
    assert not bound.diverged(near)
