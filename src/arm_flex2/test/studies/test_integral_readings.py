"""The readings of flex2's integral action: each changes only what it names, the as-run one is the
stack's, and no reading that acts through the motor currents can give Table 3's pid_ff e5 with its e1."""
import dataclasses
import math

import numpy as np
import pytest

from arm_flex2.studies import integral_readings as ir
from arm_flex2.analysis import windowed_extremes
from arm_flex2.published_tables import TABLE3
from arm_common.motor_law import MotorLaw
from arm_common.scenarios import load
from arm_common.system import simulate
from arm_flex2 import gains
from arm_flex2.references import reference
from arm_flex2 import model as fm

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


def test_a_reading_changes_nothing_it_does_not_name():
    r = ir.Reading("r", "what", "basis")
    assert (r.kind, r.signs, r.ki, r.start, r.preload, r.limit, r.spring_offset, r.update, r.statistic) == (
        "law", (1.0, 1.0, 1.0, 1.0), "as_run", 0.0, False, math.inf, False, "left", "max_abs")
    assert ir.AS_RUN == ir.Reading(ir.AS_RUN.name, ir.AS_RUN.what, ir.AS_RUN.basis)
    assert ir.POSITIONS == [0, 2, 4, 6] and ir.WINDOW == (15.0, 20.0)


def test_the_readings_tried_each_once_by_name():
    names = [r.name for r in ir.READINGS]
    assert len(names) == len(set(names)) == 22 and ir.BY_NAME == {r.name: r for r in ir.READINGS}
    assert [r.name for r in ir.READINGS if r.kind == "statistic"] == [
        "stat_max", "stat_min", "stat_mean", "stat_final", "stat_at_largest_norm"]
    assert [ir.BY_NAME[f"flip_{n}"].signs for n in ("e1", "e5")] == [(-1.0, 1.0, 1.0, 1.0), (1.0, 1.0, -1.0, 1.0)]
    assert (ir.BY_NAME["preloaded"].preload, ir.BY_NAME["from_window"].start, ir.BY_NAME["limited_1000"].limit,
            ir.BY_NAME["spring_offset"].spring_offset, ir.BY_NAME["exact"].update) == (True, 15.0, 1000.0, True,
                                                                                       "exact")
    assert {r.statistic for r in ir.READINGS if r.kind == "statistic"} <= set(ir.STATISTICS)


def test_the_integral_matrices_read_ki_in_each_way_the_text_allows():
    as_run = ir.integral_matrix(ir.AS_RUN, K, A, B)
    assert np.array_equal(ir.integral_matrix(ir.BY_NAME["state_order"], K, A, B), as_run[:, [0, 2, 1, 3]])
    assert np.allclose(ir.integral_matrix(ir.BY_NAME["degrees"], K, A, B), as_run * 180 / math.pi)
    assert np.array_equal(ir.integral_matrix(ir.BY_NAME["flip_e7"], K, A, B)[:, 3], -as_run[:, 3])


def test_the_window_statistics_read_the_window_within_a_nanosecond():
    t = np.array([14.9999999995, 15.5, 20.0000000005, 20.1])
    e = np.zeros((4, 8))
    e[:, 0] = [1.0, 2.0, 3.0, 100.0]
    assert ir.window_statistic(t, e, "max")["e1"] == 3.0 and ir.window_statistic(t, e, "min")["e1"] == 1.0
    assert ir.window_statistic(t, e, "final")["e1"] == 3.0 and ir.window_statistic(t, e, "mean")["e1"] == 2.0
    assert ir.window_statistic(t, e, "max", window=(15.5, 15.5))["e1"] == 2.0
    assert list(ir.window_statistic(t, e, "max")) == [f"e{i}" for i in range(1, 9)]


def test_the_integrand_is_the_position_errors_and_with_the_spring_offset_the_motors_against_the_balance():
    law = ir.ReadingLaw(ir.AS_RUN, np.zeros((2, 8)), np.eye(2, 4), P, 1e-3)
    x_ref, _ = reference("point", 0.0)
    x = x_ref + np.arange(8) * 0.01
    assert np.allclose(law.integrand(x, x_ref), -np.array([0.0, 0.02, 0.04, 0.06]))
    offset = ir.ReadingLaw(ir.BY_NAME["spring_offset"], np.zeros((2, 8)), np.eye(2, 4), P, 1e-3)
    G = fm.gravity(P, x_ref[0], x_ref[2])
    assert np.allclose(offset.integrand(x, x_ref), -np.array([0.0, 0.02, 0.04, 0.06]) + [0, 0, *G / P.k_s])


def test_a_preloaded_integral_starts_on_the_current_it_is_given_and_a_limit_clips_it():
    Ki = np.array([[1.0, 0.0, 2.0, 0.0], [0.0, 3.0, 0.0, 1.0]])
    law = ir.ReadingLaw(ir.BY_NAME["preloaded"], np.zeros((2, 8)), Ki, P, 1e-3, preload=np.array([5.0, -7.0]))
    assert np.allclose(Ki @ law.z, [5.0, -7.0]) and np.allclose(law.integral_current(), [5.0, -7.0])
    limited = ir.ReadingLaw(ir.Reading("l", "", "", limit=4.0), np.zeros((2, 8)), Ki, P, 1e-3,
                            preload=np.array([5.0, -7.0]))
    assert np.array_equal(limited.integral_current(), [4.0, -4.0])
    assert np.array_equal(ir.ReadingLaw(ir.AS_RUN, np.zeros((2, 8)), Ki, P, 1e-3).z, np.zeros(4))


def test_a_step_of_a_reading_law_carries_the_pd_gain_and_the_reference():
    K0 = np.arange(16.0).reshape(2, 8)
    law = ir.ReadingLaw(ir.AS_RUN, K0, np.eye(2, 4), P, 0.1)
    x_ref, rate = reference("rotating", 1.0)
    step = law.step(1.0, x_ref, x_ref, rate)
    assert np.array_equal(step.gain, K0) and np.array_equal(step.reference, x_ref)
    assert np.array_equal(step.reference_rate, rate) and np.array_equal(step.current, [0.0, 0.0])


def test_the_exact_plant_carries_the_integral_and_the_time_beside_the_arm():
    plant = ir.ExactIntegralPlant(P, "rotating", 1e-3, 10)
    assert plant.joint_names == fm.JOINT_NAMES and plant.motor_names == fm.MOTOR_NAMES
    assert np.array_equal(plant.initial_state(), np.zeros(13))
    y = np.arange(13.0) * 0.1
    J = plant._jacobian(y)
    assert np.array_equal(J[:8, :8], fm.jacobian(P, y[:8])) and np.array_equal(J[8:12, ir.POSITIONS], -np.eye(4))
    x_ref, rate = reference("rotating", y[12])
    assert np.array_equal(J[8:12, 12], rate[ir.POSITIONS]) and not J[12].any()
    f = plant._f(y, np.array([1.0, 2.0]))
    assert np.array_equal(f[:8], fm.derivative(P, y[:8], np.array([1.0, 2.0])))
    assert np.array_equal(f[8:12], x_ref[ir.POSITIONS] - y[ir.POSITIONS]) and f[12] == 1.0
    positions, velocities, effort = plant.measure(y, [3.0, 4.0])
    assert np.array_equal(positions, y[0:8:2]) and np.array_equal(velocities, y[1:8:2])
    assert np.array_equal(effort, [3.0, 4.0])


def test_the_augmented_law_acts_on_the_integral_through_minus_ki():
    law = MotorLaw(current=np.array([1.0, 2.0]), gain=np.ones((2, 8)), reference=np.arange(8.0),
                   reference_rate=np.ones(8), current_limit=30.0)
    Ki = np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]])
    aug = ir._augmented_law(law, Ki)
    assert np.array_equal(aug.gain, np.hstack([np.ones((2, 8)), -Ki, np.zeros((2, 1))]))
    assert np.array_equal(aug.reference, np.concatenate([np.arange(8.0), np.zeros(5)]))
    assert np.array_equal(aug.reference_rate, np.concatenate([np.ones(8), np.zeros(5)]))
    assert aug.current_limit == 30.0 and np.array_equal(aug.current, [1.0, 2.0])
    y = np.concatenate([np.arange(8.0), [0.1, 0.2, 0.3, 0.4], [0.0]])
    assert np.allclose(aug.current_at(y, 0.0), [1.0, 2.0] + Ki @ [0.1, 0.2, 0.3, 0.4])   # K e + K_i' z


def test_a_reading_run_reads_its_errors_and_tables():
    t = np.linspace(14.0, 20.0, 7)
    x = np.zeros((7, 8))
    x[:, 0] = [9, 1, 2, 3, 4, -5, 0.5]
    run = ir.ReadingRun(t, x, np.zeros((7, 8)), None)
    assert np.array_equal(run.errors, x) and run.extra == {}
    assert run.table() == ir.window_statistic(t, x, "max_abs") and run.table("final")["e1"] == 0.5


def test_an_error_bound_leaves_the_rest_to_the_sims_check():
    class Check:
        calls = 0

        def diverged(self, x):
            Check.calls += 1
            return bool(np.abs(x).max() > 1e4)
    bound = ir.ErrorBound(Check(), "point", 0.5, bound=1.0, after=1.0)
    assert (bound.kind, bound.Ts, bound.bound, bound.after, bound.steps) == ("point", 0.5, 1.0, 1.0, 0)
    near, _ = reference("point", 0.0)
    far = np.zeros(8)                                                  # 1.57 rad from x̃3
    assert [bound.diverged(far), bound.diverged(far)] == [False, False]   # t = 0.5, 1.0 s: not after 1 s
    assert not bound.diverged(near + 0.9) and Check.calls == 3         # within the bound: the sim's check decides
    assert bound.diverged(far) and Check.calls == 3                    # t = 2 s: the bound decides
    late = ir.ErrorBound(Check(), "point", 1.0, bound=1.0, after=100.0)
    assert late.diverged(np.full(8, 2e4)) and Check.calls == 4
    assert ir.ErrorBound(Check(), "point", 1.0, bound=1.0).after == 5.0


def test_a_reading_runs_in_policy_mode_only_and_the_exact_integral_is_the_plain_one():
    settings = load("flex2-point").with_overrides({"controller": "pid_ff", "duration": 0.002}).settings
    with pytest.raises(ValueError, match=r"^the readings are of the policy-mode reproduction \(command=policy\)$"):
        ir.run_reading(ir.AS_RUN, {**settings, "command": "zoh"})
    for name in ("preloaded", "from_window", "limited_1000", "spring_offset"):
        with pytest.raises(ValueError, match=rf"^reading '{name}': update='exact' integrates the plain integral only$"):
            ir.run_reading(dataclasses.replace(ir.BY_NAME[name], update="exact"), settings)
    run = ir.run_reading(ir.BY_NAME["exact"], settings)
    assert run.extra["z"].shape == (3, 4) and np.array_equal(run.extra["z"][0], np.zeros(4))
    assert run.x.shape == (3, 8) and np.all(run.extra["z"][2] != 0.0)


def test_a_controller_without_integral_runs_as_the_stack_whatever_the_reading():
    settings = load("flex2-point").with_overrides({"controller": "pd", "duration": 0.003}).settings
    twin = simulate("flex2", settings)
    for reading in (ir.BY_NAME["printed_sign"], ir.BY_NAME["exact"]):
        run = ir.run_reading(reading, settings)
        assert np.array_equal(run.x, twin.x) and run.extra == {}


def test_an_error_bound_ends_a_reading_run_that_leaves_the_reference():
    settings = load("flex2-point").with_overrides({"controller": "pd", "duration": 0.01}).settings
    run = ir.run_reading(ir.AS_RUN, settings, error_bound=1e-9)          # after 5 s: never here
    assert run.diverged_at is None
    bound = ir.ErrorBound(ir.DivergenceCheck(1e4), "point", 1e-3, bound=0.1, after=0.0)
    assert bound.diverged(np.zeros(8))


def test_the_reading_feedback_is_pd_alone_or_pd_and_the_readings_integral():
    from arm_common.parameters import validate
    from arm_flex2.control_parameters import LQR_PID_PARAMETERS
    ctl = validate(LQR_PID_PARAMETERS, {"integral": True})
    pd, law, Ki = ir.reading_feedback(ir.BY_NAME["rows_swapped"], ctl)
    assert pd.Ki is None and np.array_equal(pd.K, K) and law.reading is ir.BY_NAME["rows_swapped"]
    assert np.array_equal(Ki, ir.integral_matrix(ir.BY_NAME["rows_swapped"], K, A, B)) and law.Ts == ctl["Ts"]
    assert ir.reading_feedback(ir.AS_RUN, {**ctl, "integral": False})[1:] == (None, None)


def test_the_rest_with_a_spring_offset_and_with_the_physical_feedforward():
    offset = ir.rest_errors(P, KI, spring_offset=True)
    G = fm.gravity(P, math.pi / 3, math.pi / 2)
    # The integral drives K_i'(x̃ − x + offset) to zero: the motors rest near x̃ + G(x̃)/k_s instead.
    assert offset["e1"] == pytest.approx(0.0, abs=1e-5) and offset["e5"] == pytest.approx(G[0] / P.k_s, rel=0.05)
    physical = ir.rest_errors(P, feedforward="physical")
    published = ir.rest_errors(P)
    assert physical["e1"] != published["e1"] and set(physical) == {"e1", "e3", "e5", "e7", "U"}
