"""A study result of known numbers, shaped as arm_flex2.studies.implementability.study writes it."""
import pytest


def row(Ts, status="stable", errors=(0.01, -0.02, 0.03, -0.04), peak=(90.0, 140.0), steady=(-21.0, 4.5),
        diverged_at=None, error=None):
    stable = status == "stable"
    return {"Ts": Ts, "variant": "physical", "status": status, "diverged": not stable, "diverged_at": diverged_at,
            "error": error, **dict(zip(("e1", "e3", "e5", "e7"), errors if stable else (None,) * 4)),
            "max_abs_position_error": max(abs(e) for e in errors) if stable else None,
            "U_peak": list(peak) if status != "no design" else None, "U_steady": list(steady) if stable else None,
            "wall_s": 1.0, "cpu_s": 0.5}


def entry(at_reference, with_start, limit, first_unstable, horizon_s, steps, dlqr):
    return {"linear": {"at_reference": at_reference, "at_start": with_start, "with_start": with_start,
                       "t_samples": 1, "wall_s": 0.1, "cpu_s": 0.1},
            "measured": {"limit": limit, "first_unstable": first_unstable, "horizon_s": horizon_s,
                         "steps_at_limit": steps},
            "dlqr": dlqr}


def known_result():
    point = {"name": "point", "reference": "point", "m2": 1.0, "L2": 0.8}
    rotating = {"name": "rotating m2=1 L2=0.10", "reference": "rotating", "m2": 1.0, "L2": 0.1}
    return {
        "cases": [
            {"case": point, "variants": {
                "published": entry(5.76e-4, 1.39e-4, 1.69e-4, 1.71e-4, 0.1, 592,
                                   [row(1e-3, errors=(1.09, 1.6, 1.06, 1.64)), row(5e-3, errors=(1.3, 2.0, 1.2, 2.1))]),
                "physical": entry(1.97e-4, 6.47e-5, 6.9e-5, 6.98e-5, 0.1, 1449,
                                  [row(1e-3), row(5e-3, errors=(0.01, -0.02, 0.033, -0.04))])}},
            {"case": rotating, "variants": {
                "published": entry(4.23e-6, 4.23e-6, 4.28e-6, 4.32e-6, 0.001, 234,
                                   [row(1e-3, "diverged", diverged_at=1.15, peak=(9.4e4, 5.4e4)),
                                    row(5e-3, "no design", error="LinAlgError: " + "x" * 80)]),
                "physical": entry(4.75e-6, 4.75e-6, 4.75e-6, 4.81e-6, 0.001, 210,
                                  [row(1e-3, errors=(0.004, -0.0857, -0.02, -0.07), peak=(96.5, 13.5),
                                       steady=(-16.4, 7.39)),
                                   row(5e-3, "diverged", diverged_at=0.005, peak=(2.2e3, 13.2))])}}],
        "variants": ["published", "physical"],
        "meta": {"quick": True, "Ts_list": [1e-3, 5e-3], "duration": 2.0, "window": [1.5, 2.0],
                 "horizons": {"point": 0.1, "rotating": 0.001}, "max_steps": 6000, "criterion": "THE CRITERION",
                 "DLQR_Q": [1e4, 1.0, 1e4, 1.0, 100.0, 0.01, 100.0, 0.01], "DLQR_R": [1.0, 1.0], "workers": 2,
                 "t_samples_rotating": 41, "cpu_linear_s": 0.5, "cpu_measured_s": 0.9, "cpu_dlqr_s": 0.7,
                 "wall_s": 13.6},
        "summary": ["first sentence.", "second sentence."],
    }


@pytest.fixture
def result():
    return known_result()
