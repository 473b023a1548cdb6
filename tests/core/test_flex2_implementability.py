"""The implementability study (arm_analysis.flex2.implementability): the zoh limit of the published K, linear and
measured with the stack's numpy twin, and the dlqr design at practical periods."""
import json
import math

import numpy as np
import pytest

from arm_analysis.flex2 import implementability as fi
from arm_common.system import simulate
from arm_models.flex2.model import Flex2Params

POINT = fi.CASES[0]


def _point_params(variant):
    p = Flex2Params(m2=POINT["m2"], L2=POINT["L2"], variant=variant)
    return p, fi.published_gain(p)


def zoh_limit_by_a_second_method(params, K, states, lo=1e-7, hi=1e-2, ratio=1.01):
    """The linear zoh limit computed independently of the module, to check it where no spec value exists: its
    own Jacobian (central differences of the model's derivative, another step), scipy's zoh discretisation
    (signal.cont2discrete) in place of flex2_gains.zoh_model, and a plain geometric scan (1 % apart) in place of
    the module's scan-and-bisect. Returns the last stable period of the scan."""
    from scipy.signal import cont2discrete
    f, B = fi.fm.derivative_function(params), fi.fm.input_matrix(params)

    def jacobian(x, h=1e-6):
        cols = []
        for j in range(8):
            d = np.zeros(8)
            d[j] = h * max(1.0, abs(x[j]))
            cols.append((f(x + d, np.zeros(2)) - f(x - d, np.zeros(2))) / (2 * d[j]))
        return np.array(cols).T

    As = [jacobian(np.asarray(x, dtype=float)) for x in states]
    Ts, last_stable = lo, 0.0
    while Ts <= hi:
        with np.errstate(all="ignore"):
            for A in As:
                Ad, Bd, *_ = cont2discrete((A, B, np.eye(8), np.zeros((8, 2))), Ts, method="zoh")
                M = Ad - Bd @ K
                if not np.all(np.isfinite(M)) or max(abs(np.linalg.eigvals(M))) >= 1.0:
                    return last_stable
        last_stable, Ts = Ts, Ts * ratio
    return last_stable


def test_linear_limit_point_published_matches_spec_worst_over_the_start():
    # docs/flex2-model.md's ≈ 1.4e-4 s is the worst over the trajectory, which starts at x(0) = 0 (θ2 = 0, the
    # straight arm); at the point reference itself (θ2 = π/2) the loop tolerates about 4× more.
    p, K = _point_params("published")
    with_start = fi.linear_zoh_limit(p, K, "point", [0.0], extra_states=[np.zeros(8)])
    assert 1.4e-4 / 2 <= with_start <= 1.4e-4 * 2
    # No spec value at the reference: the second method's, within its 1 % grid.
    at_reference = fi.linear_zoh_limit(p, K, "point", [0.0])
    x_ref = fi.reference("point", 0.0)[0]
    assert at_reference == pytest.approx(zoh_limit_by_a_second_method(p, K, [x_ref]), rel=0.012)
    assert at_reference > 3 * with_start
    # The limit is a real boundary of the zoh closed loop: Schur-stable just below, not just above.
    A = fi.linearisations(p, "point", [], [np.zeros(8)])
    B = fi.fm.input_matrix(p)
    assert fi._schur_stable(A, B, K, 0.99 * with_start)
    assert not fi._schur_stable(A, B, K, 1.01 * with_start)


def test_linear_limit_point_physical_matches_spec():
    p, K = _point_params("physical")
    with_start = fi.linear_zoh_limit(p, K, "point", [0.0], extra_states=[np.zeros(8)])
    assert 6.5e-5 / 2 <= with_start <= 6.5e-5 * 2


def test_linear_limit_rotating_is_microseconds_and_sees_the_trajectory():
    case = fi.CASES[1]   # m2 = 1, L2 = 0.05
    p = Flex2Params(m2=case["m2"], L2=case["L2"], variant="published")
    K = fi.published_gain(p)
    samples = np.linspace(0, 20, 21)
    worst = fi.linear_zoh_limit(p, K, "rotating", samples, rel_tol=1e-2)
    # No spec value: the second method's, within the module's 1 % tolerance and the scan's 1 % grid.
    states = [fi.reference("rotating", float(t))[0] for t in samples]
    assert worst == pytest.approx(zoh_limit_by_a_second_method(p, K, states), rel=0.025)
    assert worst < 1e-5   # microseconds: the rotating case cannot run as a sampled loop at any practical period
    # Worst over the trajectory: never above the limit at any single sample.
    single = fi.linear_zoh_limit(p, K, "rotating", [1.0], rel_tol=1e-2)
    assert worst <= single * 1.02


def test_bisection_brackets_the_measured_limit():
    settings = fi.case_settings(POINT, "published")
    horizon = 0.1
    m = fi.measure_zoh_limit(settings, horizon, 7e-5, 2.8e-4)
    limit = m["limit"]
    assert m["first_unstable"] / limit <= 1.02 + 1e-9
    assert 1.4e-4 / 2 <= limit <= 1.4e-4 * 2
    assert fi.measured_zoh_limit(settings, horizon, 7e-5, 2.8e-4) == limit
    below = fi.probe_zoh(settings, 0.8 * limit, horizon)
    above = fi.probe_zoh(settings, 1.25 * limit, horizon)
    assert not fi._unstable(below, m["stable_metric"])
    assert below["diverged_at"] is None
    assert fi._unstable(above, m["stable_metric"])
    # The same verdicts straight from the twin.
    run_above = simulate("flex2", {**settings, "command": "zoh", "gains": "published", "controller": "pd",
                           "substeps": 1, "Ts": 1.25 * limit, "duration": horizon})
    assert run_above.diverged_at is not None


@pytest.mark.parametrize("case", [fi.CASES[0], fi.CASES[3]], ids=["point", "rotating-m0.1-L0.10"])
def test_dlqr_at_1ms_is_stable_with_physical_currents(case):
    rows = fi.dlqr_sweep(fi.case_settings(case, "physical"), [1e-3])
    (row,) = rows
    assert row["Ts"] == 1e-3 and not row["diverged"]
    assert max(row["U_peak"]) < 1e3
    assert all(math.isfinite(row[k]) for k in ("e1", "e3", "e5", "e7"))
    assert row["max_abs_position_error"] < 0.5
    # At rest (point) the current is the gravity current G/k_t: tens of amperes, not 10³.
    assert max(abs(u) for u in row["U_steady"]) < 50


def test_quick_study_writes_its_files_and_plot_data_equals_rows(tmp_path, monkeypatch):
    said = []
    monkeypatch.setattr(fi._TaskProgress, "LINE_EVERY_S", 0.0)   # a line per task, not every 5 s
    result = fi.study(tmp_path, quick=True, progress=said.append)
    # A word before the long work, then its progress up to the last of its 2 x 2 x (2 Ts + 2) tasks.
    assert said[0].startswith("implementability: the zoh study of 2 cases x 2 variants, 16 tasks")
    assert said[-1].startswith("implementability: 16/16 tasks done") and "ETA 0 s" in said[-1]
    assert len(said) == 17
    for name in ("implementability.json", "implementability.md", "implementability.png"):
        assert (tmp_path / name).is_file() and (tmp_path / name).stat().st_size > 0
    data = json.loads((tmp_path / "implementability.json").read_text())
    assert data["meta"]["quick"] is True
    assert len(data["cases"]) == len(fi.QUICK_CASES)
    panels = data["plot"]["panels"]
    for entry in data["cases"]:
        name = entry["case"]["name"]
        for variant in data["variants"]:
            v = entry["variants"][variant]
            assert v["linear"]["with_start"] > 0 and v["measured"]["limit"] > 0
            ok = [r for r in v["dlqr"] if not r["diverged"]]
            err = panels[f"max_abs_position_error/{variant}"][name]
            cur = panels[f"peak_current/{variant}"][name]
            assert err["Ts"] == [r["Ts"] for r in ok] == cur["Ts"]
            assert err["y"] == [r["max_abs_position_error"] for r in ok]
            assert cur["y"] == [max(r["U_peak"]) for r in ok]
    md = (tmp_path / "implementability.md").read_text()
    assert "linear at x̃(t)" in md and "dlqr" in md
    assert result["plot"] == data["plot"]
