"""flex2 implementability: can the published controller run as a plain sampled loop, and what does a sampled
design achieve? (the study the dissertation does not make; docs/flex2-model.md, "Stiffness and the two command
modes").

For each case (``point`` with m2 = 1, L2 = 0.8 and ``rotating`` with the four (m2, L2) of Tables 4–7) and each
model variant (``published``, ``physical``):

- `linear_zoh_limit`: the largest period Ts for which the zero-order-hold closed loop Ad − Bd·K (published K,
  oriented to the variant) is Schur-stable at the linearisation A(x̃(t)) about the reference state at every
  sampled time — the reference's velocities included (they enter the Coriolis terms of A). Optionally further
  states (`extra_states`) are added to the worst case; the study adds x(0) = 0, the start every run has to
  pass through (the "worst over the trajectory" limits of docs/flex2-model.md hold there, not at x̃).
- `measured_zoh_limit`: the same limit measured with the stack (`System.simulate`, the twin bit-identical to the ROS
  run): command = zoh, gains = published, controller = pd, by bisection on a log scale over a finite horizon.
- `dlqr_sweep`: the sampled design `gains = dlqr` (DLQR_Q/R on the zero-order-hold model at Ts) in zoh mode with
  pd_ff and the physical feedforward, 20 s runs: the windowed signed errors of Tables 3–7 and the currents.
- `study`: all of it for every case and variant, written as implementability.json / .md / .png.

Run it:  ``eval "$(./arm env)"; python -m arm_analysis.flex2.implementability OUT_DIR [--quick]``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
import warnings
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path

import numpy as np

from arm_analysis import report_writer
from arm_analysis.flex2.analysis import ERROR_SIGN, windowed_extremes
from arm_common.system import simulate
from arm_common.scenarios import load
from arm_control.flex2 import gains as flex2_gains
from arm_control.flex2.references import reference
from arm_models.flex2 import model as fm

POSITION_COLUMNS = (0, 2, 4, 6)          # e1, e3, e5, e7
POSITION_NAMES = ("e1", "e3", "e5", "e7")
VARIANTS = ("published", "physical")
CASES = (
    {"name": "point", "reference": "point", "m2": 1.0, "L2": 0.8},
    {"name": "rotating m2=1 L2=0.05", "reference": "rotating", "m2": 1.0, "L2": 0.05},
    {"name": "rotating m2=1 L2=0.10", "reference": "rotating", "m2": 1.0, "L2": 0.10},
    {"name": "rotating m2=0.1 L2=0.10", "reference": "rotating", "m2": 0.1, "L2": 0.10},
    {"name": "rotating m2=0.1 L2=0.05", "reference": "rotating", "m2": 0.1, "L2": 0.05},
)
QUICK_CASES = (CASES[0], CASES[2])
DLQR_TS = (0.25e-3, 0.5e-3, 1e-3, 2e-3, 5e-3, 10e-3)
WINDOW = (15.0, 20.0)
# Divergence criterion of the measured limit (also written into the report).
GROWTH_FACTOR = 10.0     # unstable if max |position error| over the horizon's last 10 % exceeds 10× the stable run's
TAIL_FRACTION = 0.10
CRITERION = (f"unstable = the twin reports diverged_at (|x| > 1e4 or non-finite), or max |x_i − x̃_i| "
             f"(i = 1, 3, 5, 7) over the last {TAIL_FRACTION:.0%} of the horizon exceeds "
             f"{GROWTH_FACTOR:g}× its value on the bracket's stable end (a Ts checked stable first)")
# Horizons of the measured limit: the point case is affordable over 0.5 s; the rotating limit sits near 1e-6 s
# (1e6 steps per simulated second), so its horizon is short and capped in steps.
HORIZON_S = {"point": 0.5, "rotating": 0.010}
MAX_STEPS = 6000


# ---------------------------------------------------------------------------------------------------------
# settings

def case_settings(case: dict, variant: str, **overrides) -> dict:
    """The scenario's settings (scenarios/flex2-<reference>.yaml) for one case and variant."""
    scn = load(f"flex2-{case['reference']}")
    return scn.with_overrides({"m2": float(case["m2"]), "L2": float(case["L2"]), "variant": variant,
                               **overrides}).settings


def published_gain(params: fm.Flex2Params) -> np.ndarray:
    """The published K oriented to the variant, exactly as the twin uses it (gains = published)."""
    return flex2_gains.design(params, "published")["K"]


# ---------------------------------------------------------------------------------------------------------
# the linear estimate

def _schur_stable(As: list[np.ndarray], B: np.ndarray, K: np.ndarray, Ts: float) -> bool:
    for A in As:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")          # expm of an unstable A over a long Ts overflows
            Ad, Bd = flex2_gains.zoh_model(A, B, Ts)
            M = Ad - Bd @ K
        if not np.all(np.isfinite(M)) or np.max(np.abs(np.linalg.eigvals(M))) >= 1.0:
            return False
    return True


def linearisations(params: fm.Flex2Params, reference_kind: str, t_samples, extra_states=()) -> list:
    """A = ∂f/∂x at x̃(t) for each sampled t (velocities of x̃ included), then at each extra state."""
    states = [reference(reference_kind, float(t))[0] for t in t_samples]
    states += [np.asarray(x, dtype=float) for x in extra_states]
    return [fm.jacobian(params, x) for x in states]


def linear_zoh_limit(params: fm.Flex2Params, K: np.ndarray, reference_kind: str, t_samples,
                     extra_states=(), lo: float = 1e-9, hi: float = 1.0, per_decade: int = 8,
                     rel_tol: float = 1e-3) -> float:
    """Largest Ts with Ad − Bd·K Schur-stable at every linearisation A(x̃(t)), t ∈ t_samples (and at each of
    `extra_states`): the worst over the trajectory.

    Ts is scanned upward on a log grid (`per_decade` points per decade from `lo`) to the first unstable
    point, then bisected on a log scale to `rel_tol`: the result is the first loss of stability (any stable
    islands above it are not real design room). Returns 0.0 if already unstable at `lo`, `hi` if never.
    """
    As = linearisations(params, reference_kind, t_samples, extra_states)
    B = fm.input_matrix(params)
    if not _schur_stable(As, B, K, lo):
        return 0.0
    step = 10.0 ** (1.0 / per_decade)
    a, b = lo, None
    while a * step <= hi:
        if not _schur_stable(As, B, K, a * step):
            b = a * step
            break
        a *= step
    if b is None:
        return hi
    while b / a > 1.0 + rel_tol:
        mid = math.sqrt(a * b)
        a, b = (mid, b) if _schur_stable(As, B, K, mid) else (a, mid)
    return a


# ---------------------------------------------------------------------------------------------------------
# the measured limit

def _zoh_published_settings(settings: dict, Ts: float, horizon_s: float) -> dict:
    return {**settings, "command": "zoh", "gains": "published", "controller": "pd", "substeps": 1,
            "Ts": float(Ts), "duration": float(horizon_s)}


def probe_zoh(settings: dict, Ts: float, horizon_s: float) -> dict:
    """One zoh run with the published K over the horizon: divergence and the tail's max position error."""
    t0, c0 = time.perf_counter(), time.process_time()
    run = simulate("flex2", _zoh_published_settings(settings, Ts, horizon_s))
    e = np.abs(run.x - run.extra["x_ref"])[:, POSITION_COLUMNS]
    tail = e[int((1.0 - TAIL_FRACTION) * (len(e) - 1)):]
    finite = np.all(np.isfinite(tail))
    return {"Ts": float(Ts), "steps": int(len(run.t) - 1), "diverged_at": run.diverged_at,
            "tail_max_abs_error": float(tail.max()) if finite else None,
            "peak_current": float(np.abs(run.current).max()) if np.all(np.isfinite(run.current)) else None,
            "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}


def _unstable(probe: dict, stable_metric: float) -> bool:
    if probe["diverged_at"] is not None or probe["tail_max_abs_error"] is None:
        return True
    return probe["tail_max_abs_error"] > GROWTH_FACTOR * max(stable_metric, 1e-12)


def measure_zoh_limit(settings: dict, horizon_s: float, lo: float, hi: float, rel_tol: float = 0.02,
                      max_expand: int = 6) -> dict:
    """The bisection of `measured_zoh_limit` with its record: every probe, the bracket and the criterion.

    `lo` must end up stable and `hi` unstable: each is moved by factors of 2 (at most `max_expand` times)
    until it is. The stable reference metric is that of the final `lo` of this expansion.
    """
    probes = []

    def probe(Ts):
        p = probe_zoh(settings, Ts, horizon_s)
        probes.append(p)
        return p

    ref = probe(lo)
    for _ in range(max_expand):
        if ref["diverged_at"] is None and ref["tail_max_abs_error"] is not None:
            break
        lo /= 2.0
        ref = probe(lo)
    else:
        raise RuntimeError(f"no stable Ts found down to {lo:.3g} s")
    stable_metric = ref["tail_max_abs_error"]
    for _ in range(max_expand):
        if _unstable(probe(hi), stable_metric):
            break
        lo, hi = hi, 2.0 * hi
    else:
        raise RuntimeError(f"still stable at {hi:.3g} s")
    while hi / lo > 1.0 + rel_tol:
        mid = math.sqrt(lo * hi)
        if _unstable(probe(mid), stable_metric):
            hi = mid
        else:
            lo = mid
    return {"limit": lo, "first_unstable": hi, "horizon_s": float(horizon_s),
            "steps_at_limit": int(round(horizon_s / lo)), "stable_metric": stable_metric,
            "criterion": CRITERION, "probes": probes,
            "wall_s": float(sum(p["wall_s"] for p in probes)),
            "cpu_s": float(sum(p["cpu_s"] for p in probes))}


def measured_zoh_limit(settings: dict, horizon_s: float, lo: float, hi: float) -> float:
    """Largest zoh period at which the stack with the published K (controller pd) stays stable over
    `horizon_s` (criterion: `CRITERION`), by log-scale bisection between a stable `lo` and an unstable `hi`
    to 2 %. It is the limit over that horizon only: a slower instability would need a longer run."""
    return measure_zoh_limit(settings, horizon_s, lo, hi)["limit"]


# ---------------------------------------------------------------------------------------------------------
# the sampled design

def dlqr_row(settings: dict, Ts: float, window: tuple[float, float] = WINDOW) -> dict:
    """One zoh run of the dlqr design at Ts (pd_ff, physical feedforward) and its table row."""
    s = {**settings, "gains": "dlqr", "command": "zoh", "controller": "pd_ff", "feedforward": "physical",
         "substeps": 1, "Ts": float(Ts)}
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")       # ill-conditioned Riccati solves, overflow of a diverging run
            run = simulate("flex2", s)
    except Exception as exc:                      # a design that does not exist is a row, not a crash
        return {"Ts": float(Ts), "variant": s["variant"], "status": "no design", "diverged": True,
                "diverged_at": None, "error": f"{type(exc).__name__}: {exc}",
                **{k: None for k in POSITION_NAMES}, "max_abs_position_error": None, "U_peak": None,
                "U_steady": None, "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    diverged = run.diverged_at is not None
    row = {"Ts": float(Ts), "variant": s["variant"], "status": "diverged" if diverged else "stable",
           "diverged": diverged, "diverged_at": run.diverged_at, "error": None}
    cur = run.current
    row["U_peak"] = ([float(v) for v in np.abs(cur).max(axis=0)] if len(cur) and np.all(np.isfinite(cur))
                     else None)
    if row["diverged"]:
        row.update({k: None for k in POSITION_NAMES})
        row.update(max_abs_position_error=None, U_steady=None)
    else:
        e = ERROR_SIGN * (run.x - run.extra["x_ref"])
        w = windowed_extremes(run.t, e, window)
        row.update({k: w[k]["signed"] for k in POSITION_NAMES})
        row["max_abs_position_error"] = max(w[k]["max_abs"] for k in POSITION_NAMES)
        tc = run.t[:-1]                          # current[k] is held over [t_k, t_k+1)
        mask = (tc >= window[0] - 1e-9) & (tc <= window[1] + 1e-9)
        row["U_steady"] = [float(v) for v in cur[mask].mean(axis=0)]
    row["wall_s"], row["cpu_s"] = wall, cpu
    return row


def dlqr_sweep(settings: dict, Ts_list=DLQR_TS, window: tuple[float, float] = WINDOW) -> list[dict]:
    """Rows (one per Ts) of the dlqr design in zoh mode with pd_ff + physical feedforward, for the variant
    and duration of `settings`: Ts, e1/e3/e5/e7 (signed windowed extremes), max |position error|,
    peak |U| per motor (whole run), steady U per motor (mean over the window), diverged flag (True also
    when no design exists: status "no design", the Riccati solver's message in `error`)."""
    return [dlqr_row(settings, Ts, window) for Ts in Ts_list]


# ---------------------------------------------------------------------------------------------------------
# the study

def _t_samples(case: dict, quick: bool):
    if case["reference"] == "point":
        return [0.0]
    return np.linspace(0.0, 20.0, 41 if quick else 201)


def _linear_entry(case: dict, variant: str, quick: bool) -> dict:
    t0, c0 = time.perf_counter(), time.process_time()
    params = fm.Flex2Params(m2=case["m2"], L2=case["L2"], variant=variant)
    K = published_gain(params)
    ts = _t_samples(case, quick)
    at_ref = linear_zoh_limit(params, K, case["reference"], ts)
    # The first loss of stability over a union of linearisations is the smallest of theirs: the same as
    # linear_zoh_limit(..., ts, extra_states=[x0]) without re-scanning every sample.
    at_start = linear_zoh_limit(params, K, case["reference"], [], extra_states=[np.zeros(8)])
    return {"at_reference": at_ref, "at_start": at_start, "with_start": min(at_ref, at_start),
            "t_samples": len(ts), "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}


def _measured_task(case: dict, variant: str, horizon_s: float, lo: float, hi: float) -> dict:
    return measure_zoh_limit(case_settings(case, variant), horizon_s, lo, hi)


def _dlqr_task(case: dict, variant: str, Ts: float, duration: float, window) -> dict:
    return dlqr_row(case_settings(case, variant, duration=duration), Ts, window)


def _plot(result: dict, path: Path) -> dict:
    """Error and peak current against Ts (log axes), one column per variant, one line per case. Returns the
    data behind every line (panel → case → {Ts, y}), taken from the drawn lines."""
    variants = sorted(result["variants"], key=lambda v: v != "physical")   # the engineering variant first
    fig = report_writer.figure(figsize=(6 * len(variants), 7.5))
    axes = fig.subplots(2, len(variants), sharex=True, squeeze=False)
    data = {}
    quantities = (("max_abs_position_error", "max |e1,e3,e5,e7| over the window [rad]"),
                  ("peak_current", "peak |U| over the run, max over motors [A]"))
    for j, variant in enumerate(variants):
        for i, (q, label) in enumerate(quantities):
            ax = axes[i][j]
            panel = data.setdefault(f"{q}/{variant}", {})
            for entry in result["cases"]:
                rows = [r for r in entry["variants"][variant]["dlqr"] if not r["diverged"]]
                xs = [r["Ts"] for r in rows]
                ys = [r["max_abs_position_error"] if q == "max_abs_position_error" else max(r["U_peak"])
                      for r in rows]
                line, = ax.plot(xs, ys, "o-", label=entry["case"]["name"])
                panel[entry["case"]["name"]] = {"Ts": [float(v) for v in line.get_xdata()],
                                                "y": [float(v) for v in line.get_ydata()]}
                bad = [r["Ts"] for r in entry["variants"][variant]["dlqr"] if r["diverged"]]
                if bad:   # x in data, y in axes coordinates: at the top of the panel
                    ax.plot(bad, [0.97] * len(bad), "x", color=line.get_color(),
                            transform=ax.get_xaxis_transform())
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            ax.set_ylabel(label)
            ax.set_title(f"dlqr, zoh, pd_ff + physical ff — {variant} variant")
            if i == 1:
                ax.set_xlabel("Ts [s]")
            ax.legend(fontsize=7)
    fig.text(0.01, 0.005, "x = diverged or no design exists (drawn at the top of the panel)", fontsize=7)
    report_writer.save_figure(fig, path)
    return data


def _fmt(v, digits=3):
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    if v == 0:
        return "0"
    return f"{v:.{digits}g}"


def _markdown(result: dict) -> str:
    L = ["# flex2 implementability: the published gains as a sampled loop, and a sampled design", ""]
    L += ["The published controller is a continuous-time law whose closed loop has poles near "
          "−2.8·10⁶ s⁻¹. This report asks the question the dissertation does not: at which control period "
          "Ts can it run as a plain sampled loop (`command=zoh`: one current per step, held), and what a "
          "design for a sampled loop (`gains=dlqr`) achieves at practical periods.", ""]
    L += ["## Largest stable zoh period with the published K", "",
          "- *linear at x̃(t)*: Ad − Bd·K Schur-stable at the linearisation about the reference state at every "
          f"sampled t (rotating: {result['meta']['t_samples_rotating']} samples over 0–20 s, the reference "
          "velocities in the Coriolis terms; the worst sample is always t = 0, θ2 = 0: the straight arm, "
          "where det M = m1 m2 L1² L2² + m2² L1² L2² sin²θ2 is smallest and the links' modes fastest).",
          "- *linear incl. x(0)*: the same, worst also over x(0) = 0, where every run starts.",
          f"- *measured*: bisection (2 %) with `arm_sim.twin` (the stack's numpy twin, `System.simulate`), zoh, pd; "
          f"{result['meta']['criterion']}. **Over the stated horizon only.**", "",
          "| case | variant | linear at x̃(t) [s] | linear incl. x(0) [s] | measured [s] | first unstable [s] "
          "| horizon | steps | spec |", "|---|---|---|---|---|---|---|---|---|"]
    spec = {("point", "published"): "≈ 1.4e-4", ("point", "physical"): "≈ 6.5e-5"}
    for entry in result["cases"]:
        c = entry["case"]
        for v in result["variants"]:
            e = entry["variants"][v]
            m = e.get("measured") or {}
            horizon = f"{m['horizon_s'] * 1e3:.3g} ms" if m else "—"
            L.append(f"| {c['name']} | {v} | {_fmt(e['linear']['at_reference'])} | "
                     f"{_fmt(e['linear']['with_start'])} | {_fmt(m.get('limit'))} | "
                     f"{_fmt(m.get('first_unstable'))} | {horizon} | {m.get('steps_at_limit', '—')} | "
                     f"{spec.get((c['reference'], v), '≈ 1–2e-6')} |")
    L += ["", "## dlqr design in zoh mode (pd_ff, physical feedforward)", "",
          f"`gains=dlqr`: discrete LQR on the zero-order-hold model at Ts of the variant's linearisation at the "
          f"point reference (with the case's m2, L2), Q = diag{tuple(result['meta']['DLQR_Q'])}, "
          f"R = diag{tuple(result['meta']['DLQR_R'])}. Runs of {result['meta']['duration']:g} s; errors "
          f"e = x − x̃ (the tables' reading), signed value at the largest |e| over "
          f"[{result['meta']['window'][0]:g}, {result['meta']['window'][1]:g}] s; peak |U| over the whole run "
          f"(the transient from x(0) = 0); steady U = mean over the window.", ""]
    for entry in result["cases"]:
        for v in result["variants"]:
            L += [f"### {entry['case']['name']}, {v}", "",
                  "| Ts [ms] | e1 | e3 | e5 | e7 | peak U1 [A] | peak U2 [A] | steady U1 [A] | steady U2 [A] | "
                  "diverged |", "|---|---|---|---|---|---|---|---|---|---|"]
            for r in entry["variants"][v]["dlqr"]:
                up = r["U_peak"] or [None, None]
                us = r["U_steady"] or [None, None]
                div = ("no" if r["status"] == "stable" else f"yes (t = {r['diverged_at']:.3g} s)"
                       if r["status"] == "diverged" else f"no design ({r['error'][:60]})")
                L.append(f"| {r['Ts'] * 1e3:g} | " + " | ".join(_fmt(r[k], 4) for k in POSITION_NAMES)
                         + f" | {_fmt(up[0])} | {_fmt(up[1])} | {_fmt(us[0])} | {_fmt(us[1])} | {div} |")
            L.append("")
    L += ["## What it means", ""] + [f"- {s}" for s in result["summary"]] + [""]
    meta = result["meta"]
    cpu = meta["cpu_linear_s"] + meta["cpu_measured_s"] + meta["cpu_dlqr_s"]
    L += [f"Cost: {meta['wall_s']:.1f} s wall with {meta['workers']} worker process(es); CPU time "
          f"{cpu:.1f} s (linear {meta['cpu_linear_s']:.1f} s, measured {meta['cpu_measured_s']:.1f} s, "
          f"dlqr {meta['cpu_dlqr_s']:.1f} s), i.e. ≈ {cpu / max(meta['workers'], 1):.0f} s wall on "
          f"{meta['workers']} free core(s). "
          "Plot: `implementability.png` (its data: `plot` in implementability.json).", ""]
    return "\n".join(L)


def _summary(result: dict) -> list[str]:
    out = []
    measured = [(e["case"]["name"], v, e["variants"][v]["measured"]["limit"])
                for e in result["cases"] for v in result["variants"] if e["variants"][v].get("measured")]
    if measured:
        name, v, best = max(measured, key=lambda m: m[2])
        worst = min(measured, key=lambda m: m[2])
        out.append(f"The published gains are not implementable as a sampled loop at realistic rates: the most "
                   f"forgiving case ({name}, {v}) needs Ts ≤ {best:.2g} s ({1 / best / 1e3:.3g} kHz), the "
                   f"worst ({worst[0]}, {worst[1]}) Ts ≤ {worst[2]:.2g} s ({1 / worst[2] / 1e6:.3g} MHz). "
                   f"A 1 kHz loop is {1e-3 / best:.3g}× to {1e-3 / worst[2]:.3g}× too slow.")
    rows_1ms = []
    for e in result["cases"]:
        for v in result["variants"]:
            for r in e["variants"][v]["dlqr"]:
                if abs(r["Ts"] - 1e-3) < 1e-12:
                    rows_1ms.append((e["case"]["name"], v, r))
    phys = [x for x in rows_1ms if x[1] == "physical"]
    if phys:
        stable = [x for x in phys if not x[2]["diverged"]]
        if stable:
            emax = max(x[2]["max_abs_position_error"] for x in stable)
            upk = max(max(x[2]["U_peak"]) for x in stable)
            ust = max(max(abs(u) for u in x[2]["U_steady"]) for x in stable)
            out.append(f"The dlqr design at Ts = 1 ms is implementable on the physical variant: stable in "
                       f"{len(stable)} of {len(phys)} cases, position errors up to {emax:.3g} rad over the "
                       f"window, peak currents up to {upk:.3g} A (in the transient from x(0) = 0) and up to "
                       f"{ust:.3g} A (mean over the window) — instead of ~10⁶ A for the published K.")
        for name, _, r in stable:
            out.append(f"{name} (physical, 1 ms): e1/e3/e5/e7 = "
                       + "/".join(f"{r[k]:.3g}" for k in POSITION_NAMES)
                       + f" rad, peak {r['U_peak'][0]:.3g}/{r['U_peak'][1]:.3g} A, steady "
                       f"{r['U_steady'][0]:.3g}/{r['U_steady'][1]:.3g} A.")
        for name, _, r in phys:
            if r["diverged"]:
                out.append(f"{name} (physical, 1 ms): diverged.")
    pub = [x for x in rows_1ms if x[1] == "published"]
    if pub:
        bad = [x for x in pub if x[2]["diverged"] or x[2]["max_abs_position_error"] > 0.5]
        out.append(f"On the published variant the same design is no reference: {len(bad)} of {len(pub)} "
                   f"cases diverge or keep errors above 0.5 rad at 1 ms — its motor must hold "
                   f"k_s(θM + θ), which modest gains cannot (docs/flex2-model.md).")
    ts_range = (f"Ts ∈ [{min(result['meta']['Ts_list']) * 1e3:g}, "
                f"{max(result['meta']['Ts_list']) * 1e3:g}] ms")
    for v in result["variants"]:
        spreads, unstable, n_rows = [], [], 0
        for e in result["cases"]:
            rows = e["variants"][v]["dlqr"]
            n_rows += len(rows)
            ok = [r for r in rows if not r["diverged"]]
            unstable += [f"{e['case']['name']} at {r['Ts'] * 1e3:g} ms" for r in rows if r["diverged"]]
            if len(ok) > 1:
                errs = [r["max_abs_position_error"] for r in ok]
                spreads.append((max(errs) / min(errs) - 1.0, e["case"]["name"]))
        failed = ("none" if not unstable else ", ".join(unstable) if len(unstable) <= 4
                  else f"{len(unstable)} of {n_rows} runs")
        text = f"dlqr, {v} variant, across {ts_range}: no stable run: {failed}"
        if spreads:
            worst = max(spreads)
            text += (f"; where stable, the largest position error changes with Ts by at most "
                     f"{100 * worst[0]:.3g} % ({worst[1]})")
        out.append(text + ".")
    return out


def _leave_signals_to_the_parent() -> None:
    """A pool worker ignores Ctrl-C (the terminal sends it to the whole group): the study's own process decides,
    and stops the workers; no worker prints a traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _TaskProgress:
    """A line every LINE_EVERY_S while the study's tasks run: how many are done and the time left at that pace."""

    LINE_EVERY_S = 5.0

    def __init__(self, total: int, say):
        self.total, self.say, self.done = total, say, 0
        self.t0 = self.last = time.monotonic()

    def tick(self, n: int = 1) -> None:
        self.done += n
        now = time.monotonic()
        if self.say is not None and now - self.last >= self.LINE_EVERY_S:
            self.last = now
            left = (now - self.t0) / self.done * (self.total - self.done) if self.done else math.nan
            eta = f"{left:.0f} s" if math.isfinite(left) else "–"
            self.say(f"implementability: {self.done}/{self.total} tasks done ({now - self.t0:.0f} s, ETA {eta})")

    def wait(self, futures) -> None:
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=self.LINE_EVERY_S, return_when=FIRST_COMPLETED)
            self.tick(len(finished))


def study(out_dir, cases=None, quick: bool = False, variants=VARIANTS, Ts_list=None,
          workers: int | None = None, progress=None) -> dict:
    """The whole study: linear and measured zoh limits of the published K and the dlqr sweep, for every case
    and variant; writes implementability.json, .md and .png into out_dir and returns the json's dict.

    cases: default `CASES` (`QUICK_CASES` when quick). quick: a reduced version for tests (41 samples on the
    rotating reference, 0.1 s / 1 ms horizons, Ts ∈ {1, 5} ms, 2 s runs with the window [1.5, 2] s, one
    process). progress(text): told before the study starts and every few seconds while it runs.
    """
    t_start = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cases = [dict(c) for c in ((QUICK_CASES if quick else CASES) if cases is None else cases)]
    variants = tuple(variants)
    if quick:
        Ts_list = (1e-3, 5e-3) if Ts_list is None else tuple(Ts_list)
        duration, window = 2.0, (1.5, 2.0)
        horizons = {"point": 0.1, "rotating": 0.001}
        workers = 1 if workers is None else workers
    else:
        Ts_list = DLQR_TS if Ts_list is None else tuple(Ts_list)
        duration, window = 20.0, WINDOW
        horizons = dict(HORIZON_S)
        workers = min(2, os.cpu_count() or 1) if workers is None else workers
    keys = [(ci, v) for ci in range(len(cases)) for v in variants]

    tasks = _TaskProgress(len(keys) * (len(Ts_list) + 2), progress)
    if progress is not None:
        progress(f"implementability: the zoh study of {len(cases)} cases x {len(variants)} variants, {tasks.total} "
                 f"tasks on {workers} process(es) (minutes; `--set implementability=false` skips it)...")
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_leave_signals_to_the_parent) if workers > 1 else None
    try:
        def submit(fn, *args):
            if pool is None:   # one process: run it now, as a finished future
                done = Future()
                done.set_result(fn(*args))
                tasks.tick()
                return done
            return pool.submit(fn, *args)

        # The longest dlqr runs (smallest Ts, rotating) go first; the linear estimates run meanwhile.
        order = sorted(((ci, v, Ts) for ci, v in keys for Ts in Ts_list),
                       key=lambda k: (k[2], cases[k[0]]["reference"] != "rotating"))
        dlqr_futures = {k: submit(_dlqr_task, cases[k[0]], k[1], k[2], duration, window) for k in order}
        linear = {}
        for ci, v in keys:
            linear[(ci, v)] = _linear_entry(cases[ci], v, quick)
            tasks.tick()
        measured_futures = {}
        for ci, v in keys:
            lin = linear[(ci, v)]
            base = min(lin["with_start"], lin["at_reference"])
            if base <= 0:
                base = 1e-9
            horizon = min(horizons[cases[ci]["reference"]], MAX_STEPS * 0.5 * base)
            measured_futures[(ci, v)] = submit(_measured_task, cases[ci], v, horizon, 0.5 * base, 2.0 * base)
        if pool is not None:
            tasks.wait(list(measured_futures.values()) + list(dlqr_futures.values()))
        measured = {k: f.result() for k, f in measured_futures.items()}
        dlqr = {k: f.result() for k, f in dlqr_futures.items()}
    finally:
        if pool is not None:
            stopped = sys.exc_info()[0] is not None   # interrupted (or failed): no task queued, none left running
            workers_left = list((getattr(pool, "_processes", None) or {}).values()) if stopped else []
            pool.shutdown(wait=not stopped, cancel_futures=True)
            for process in workers_left:
                process.terminate()

    result = {"cases": [], "variants": list(variants)}
    for ci, case in enumerate(cases):
        entry = {"case": case, "variants": {}}
        for v in variants:
            m = dict(measured[(ci, v)])
            entry["variants"][v] = {"linear": linear[(ci, v)], "measured": m,
                                    "dlqr": [dlqr[(ci, v, Ts)] for Ts in Ts_list]}
        result["cases"].append(entry)
    wall = time.perf_counter() - t_start
    result["meta"] = {
        "quick": quick, "Ts_list": [float(t) for t in Ts_list], "duration": duration, "window": list(window),
        "horizons": horizons, "max_steps": MAX_STEPS, "criterion": CRITERION,
        "DLQR_Q": np.diag(flex2_gains.DLQR_Q).tolist(), "DLQR_R": np.diag(flex2_gains.DLQR_R).tolist(),
        "workers": workers, "t_samples_rotating": len(_t_samples({"reference": "rotating"}, quick)),
        "cpu_linear_s": float(sum(x["cpu_s"] for x in linear.values())),
        "cpu_measured_s": float(sum(x["cpu_s"] for x in measured.values())),
        "cpu_dlqr_s": float(sum(x["cpu_s"] for x in dlqr.values())),
    }
    result["summary"] = _summary(result)
    result["plot"] = {"file": "implementability.png", "x": "Ts [s]",
                      "panels": _plot(result, out_dir / "implementability.png")}
    result["meta"]["wall_s"] = time.perf_counter() - t_start
    (out_dir / "implementability.md").write_text(_markdown(result))
    (out_dir / "implementability.json").write_text(json.dumps(result, indent=2, default=float,
                                                              allow_nan=False))
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args(argv)
    result = study(args.out_dir, quick=args.quick, workers=args.workers, progress=lambda t: print(t, flush=True))
    print(f"written to {args.out_dir} in {result['meta']['wall_s']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
