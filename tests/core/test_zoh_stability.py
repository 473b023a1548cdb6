"""The README's zoh claims on the numpy twin: 5e-4 s diverges with Table 3's gains. (That 1e-4 s gives the policy
mode's Table 3 is tests/integration/test_flex2_stack.py, against the stack's 20 s policy run.)"""
from arm_common.system import simulate
from arm_common.scenarios import load


def test_zoh_at_5e4_diverges_within_two_seconds():
    base = load("flex2-point").with_overrides({"controller": "pd", "command": "zoh", "Ts": 5e-4,
                                               "substeps": 1, "duration": 2.0}).settings
    run = simulate("flex2", base)
    assert run.diverged_at is not None and run.diverged_at < 2.0
