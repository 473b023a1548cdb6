"""Long reproductions (pytest -m slow): zoh at Ts = 1e-4 s gives the policy mode's errors."""
import pytest

from arm_analysis.flex2.analysis import ERROR_SIGN, windowed_extremes
from arm_common.system import simulate
from arm_common.scenarios import load


@pytest.mark.slow
def test_zoh_at_1e4_equals_policy_at_1e3():
    base = load("flex2-point").with_overrides({"controller": "pd"}).settings
    policy = simulate("flex2", base)
    zoh = simulate("flex2", {**base, "command": "zoh", "Ts": 1e-4, "substeps": 1})
    assert zoh.diverged_at is None
    e_p = windowed_extremes(policy.t, ERROR_SIGN * (policy.x - policy.extra["x_ref"]), (15, 20))
    e_z = windowed_extremes(zoh.t, ERROR_SIGN * (zoh.x - zoh.extra["x_ref"]), (15, 20))
    for name in ("e1", "e3", "e5", "e7"):
        assert e_z[name]["signed"] == pytest.approx(e_p[name]["signed"], rel=1e-3)


@pytest.mark.slow
def test_zoh_at_5e4_diverges():
    base = load("flex2-point").with_overrides({"controller": "pd", "command": "zoh", "Ts": 5e-4,
                                               "substeps": 1, "duration": 2.0}).settings
    assert simulate("flex2", base).diverged_at is not None
