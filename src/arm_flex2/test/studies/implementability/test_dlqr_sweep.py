"""The sampled design at practical periods (arm_flex2.studies.implementability.dlqr_sweep): the dlqr design in
zoh mode, one twin run per Ts, and its table row."""
import math

import pytest

from arm_flex2.studies.implementability import dlqr_sweep as ds
from arm_flex2.studies.implementability.study import CASES, case_settings


@pytest.mark.parametrize("case", [CASES[0], CASES[3]], ids=["point", "rotating-m0.1-L0.10"])
def test_dlqr_at_1ms_is_stable_with_physical_currents(case):
    rows = ds.dlqr_sweep(case_settings(case, "physical"), [1e-3])
    (row,) = rows
    assert row["Ts"] == 1e-3 and not row["diverged"]
    assert max(row["U_peak"]) < 1e3
    assert all(math.isfinite(row[k]) for k in ("e1", "e3", "e5", "e7"))
    assert row["max_abs_position_error"] < 0.5
    # At rest (point) the current is the gravity current G/k_t: tens of amperes, not 10³.
    assert max(abs(u) for u in row["U_steady"]) < 50


