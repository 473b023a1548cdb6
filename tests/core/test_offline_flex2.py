"""The numpy twin of the stack reproduces Table 3 (pd_ff here; pd runs through the real stack in the
integration tests; pid_ff's published e5/e7 break the links' static balance, see test_published_tables and docs/flex2-model.md)."""
import pytest

from arm_analysis.flex2.analysis import ERROR_SIGN, windowed_extremes
from arm_common.system import simulate
from arm_analysis.flex2.published import TABLE3
from arm_common.scenarios import load


def test_pd_ff_reproduces_table3_position_errors():
    settings = load("flex2-point").with_overrides({"controller": "pd_ff"}).settings
    run = simulate("flex2", settings)
    errors = windowed_extremes(run.t, ERROR_SIGN * (run.x - run.extra["x_ref"]), (15.0, 20.0))
    for name in ("e1", "e3", "e5", "e7"):
        assert errors[name]["signed"] == pytest.approx(TABLE3["pd_ff"][name], rel=0.05)
