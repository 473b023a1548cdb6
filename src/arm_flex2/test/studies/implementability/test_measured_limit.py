"""The measured zoh limit of the published K (arm_flex2.studies.implementability.measured_limit): a bisection on
the stack's numpy twin whose bracket holds the limit, and verdicts the twin itself confirms."""
from arm_common.system import simulate
from arm_flex2.studies.implementability import measured_limit as ml
from arm_flex2.studies.implementability.study import CASES, case_settings

POINT = CASES[0]


def test_bisection_brackets_the_measured_limit():
    settings = case_settings(POINT, "published")
    horizon = 0.1
    m = ml.measure_zoh_limit(settings, horizon, 7e-5, 2.8e-4)
    limit = m["limit"]
    assert m["first_unstable"] / limit <= 1.02 + 1e-9
    assert 1.4e-4 / 2 <= limit <= 1.4e-4 * 2
    assert ml.measured_zoh_limit(settings, horizon, 7e-5, 2.8e-4) == limit
    below = ml.probe_zoh(settings, 0.8 * limit, horizon)
    above = ml.probe_zoh(settings, 1.25 * limit, horizon)
    assert not ml.unstable(below, m["stable_metric"])
    assert below["diverged_at"] is None
    assert ml.unstable(above, m["stable_metric"])
    # The same verdicts straight from the twin.
    run_above = simulate("flex2", {**settings, "command": "zoh", "gains": "published", "controller": "pd",
                           "substeps": 1, "Ts": 1.25 * limit, "duration": horizon})
    assert run_above.diverged_at is not None


