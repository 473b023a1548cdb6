"""The sampled design a plain sampled loop can run: `gains = dlqr` (discrete LQR on the zero-order-hold model at
Ts, `arm_flex2.gains.DLQR_Q`/`DLQR_R`) in zoh mode with pd_ff and the physical feedforward, one twin run per Ts.

Each run gives a row of the study's table: the windowed signed errors e1, e3, e5, e7 of Tables 3–7
(e = x − x̃, the value at the largest |e_i| in the window), the largest of their magnitudes, the peak |U| per
motor over the whole run (the transient from x(0) = 0) and the steady U per motor (its mean over the window).
"""
from __future__ import annotations

import time
import warnings

import numpy as np

from arm_common.system import simulate
from arm_flex2.analysis import ERROR_SIGN, POSITION_ERRORS, windowed_extremes

DLQR_TS = (0.25e-3, 0.5e-3, 1e-3, 2e-3, 5e-3, 10e-3)   # s
WINDOW = (15.0, 20.0)                                  # s: Tables 3–7's


def dlqr_settings(settings: dict, Ts: float) -> dict:
    """`settings` with the dlqr design at Ts in zoh mode: pd_ff, the physical feedforward, one sub-step."""
    return {**settings, "gains": "dlqr", "command": "zoh", "controller": "pd_ff", "feedforward": "physical",
            "substeps": 1, "Ts": float(Ts)}


def _empty_row(Ts: float, variant: str, status: str, diverged_at, error) -> dict:
    """A row without results: the errors and currents None."""
    return {"Ts": float(Ts), "variant": variant, "status": status, "diverged": status != "stable",
            "diverged_at": diverged_at, "error": error, **{k: None for k in POSITION_ERRORS},
            "max_abs_position_error": None, "U_peak": None, "U_steady": None}


def _peak_currents(current: np.ndarray) -> list[float] | None:
    """max |U| per motor [A] over the run, or None when the run has no finite currents to show."""
    if len(current) and np.all(np.isfinite(current)):
        return [float(v) for v in np.abs(current).max(axis=0)]
    return None


def _window_results(run, window: tuple[float, float]) -> dict:
    """The stable run's windowed errors and its steady current (current[k] is held over [t_k, t_k+1))."""
    w = windowed_extremes(run.t, ERROR_SIGN * (run.x - run.extra["x_ref"]), window)
    tc = run.t[:-1]
    mask = (tc >= window[0] - 1e-9) & (tc <= window[1] + 1e-9)
    return {**{k: w[k]["signed"] for k in POSITION_ERRORS},
            "max_abs_position_error": max(w[k]["max_abs"] for k in POSITION_ERRORS),
            "U_steady": [float(v) for v in run.current[mask].mean(axis=0)]}


def dlqr_row(settings: dict, Ts: float, window: tuple[float, float] = WINDOW) -> dict:
    """One zoh run of the dlqr design at Ts [s] (pd_ff, physical feedforward) and its table row, with its wall
    and CPU time. A design that does not exist (the Riccati solver fails) is a row with status "no design"."""
    s = dlqr_settings(settings, Ts)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")       # ill-conditioned Riccati solves, overflow of a diverging run
            run = simulate("flex2", s)
    except Exception as exc:                      # a design that does not exist is a row, not a crash
        row = _empty_row(Ts, s["variant"], "no design", None, f"{type(exc).__name__}: {exc}")
        return {**row, "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    diverged = run.diverged_at is not None
    row = _empty_row(Ts, s["variant"], "diverged" if diverged else "stable", run.diverged_at, None)
    row["U_peak"] = _peak_currents(run.current)
    if not diverged:
        row.update(_window_results(run, window))
    return {**row, "wall_s": wall, "cpu_s": cpu}


def dlqr_sweep(settings: dict, Ts_list=DLQR_TS, window: tuple[float, float] = WINDOW) -> list[dict]:
    """Rows (one per Ts) of the dlqr design in zoh mode with pd_ff + physical feedforward, for the variant
    and duration of `settings`: Ts, e1/e3/e5/e7 (signed windowed extremes), max |position error|,
    peak |U| per motor (whole run), steady U per motor (mean over the window), diverged flag (True also
    when no design exists: status "no design", the Riccati solver's message in `error`)."""
    return [dlqr_row(settings, Ts, window) for Ts in Ts_list]
