"""The numpy twin of the stack reproduces Table 3 for pd_ff, without ROS (all three controllers run through the real
stack in tests/integration/test_flex2_stack.py, with the same tolerances; pid_ff's published e5/e7 break the links'
static balance, see test_published_tables and docs/flex2-model.md)."""
from arm_analysis.flex2.analysis import ERROR_SIGN, windowed_extremes
from arm_common.system import simulate
from arm_common.scenarios import load

# Table 3's pd_ff column as printed, and the largest relative difference allowed, each just above what the twin
# achieves (0.090, 0.034, 0.101, 3.34 %; the stack's run is the twin's bit for bit).
PAPER_PD_FF = {"e1": 0.0202, "e3": 0.005422, "e5": -0.01861, "e7": -0.002804}
TOLERANCE = {"e1": 1.2e-3, "e3": 6e-4, "e5": 1.3e-3, "e7": 3.5e-2}


def test_pd_ff_reproduces_table3_position_errors():
    settings = load("flex2-point").with_overrides({"controller": "pd_ff"}).settings
    run = simulate("flex2", settings)
    errors = windowed_extremes(run.t, ERROR_SIGN * (run.x - run.extra["x_ref"]), (15.0, 20.0))
    for name, paper in PAPER_PD_FF.items():
        assert abs(errors[name]["signed"] - paper) <= TOLERANCE[name] * abs(paper), (name, errors[name], paper)
