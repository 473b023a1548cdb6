"""flex2 implementability: can the published controller run as a plain sampled loop, and what does a sampled
design achieve? (the study the dissertation does not make; docs/flex2-model.md, "Stiffness and the two command
modes").

For each case (``point`` with m2 = 1, L2 = 0.8 and ``rotating`` with the four (m2, L2) of Tables 4–7) and each
model variant (``published``, ``physical``):

- the linear zoh limit of the published K, at the reference and with x(0) = 0 (`linear_limit`);
- the measured zoh limit, by bisection on the stack's twin (`measured_limit`);
- the dlqr design in zoh mode at each Ts of `DLQR_TS`, 20 s runs (`dlqr_sweep`).

`study` runs them all (on `arm_flex2.studies.task_pool`'s worker processes) and writes implementability.json,
.md (`report`, its conclusions from `summary`) and .png (`plot`).

Run it:  ``eval "$(./arm env)"; python -m arm_flex2.studies.implementability.study OUT_DIR [--quick]``.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arm_common.scenarios import load
from arm_flex2 import gains, model
from arm_flex2.studies.implementability import plot, report, summary
from arm_flex2.studies.implementability.dlqr_sweep import DLQR_TS, WINDOW, dlqr_row
from arm_flex2.studies.implementability.linear_limit import linear_zoh_limit
from arm_flex2.studies.implementability.measured_limit import CRITERION, measure_zoh_limit
from arm_flex2.studies.task_pool import TaskPool

VARIANTS = ("published", "physical")
CASES = (
    {"name": "point", "reference": "point", "m2": 1.0, "L2": 0.8},
    {"name": "rotating m2=1 L2=0.05", "reference": "rotating", "m2": 1.0, "L2": 0.05},
    {"name": "rotating m2=1 L2=0.10", "reference": "rotating", "m2": 1.0, "L2": 0.10},
    {"name": "rotating m2=0.1 L2=0.10", "reference": "rotating", "m2": 0.1, "L2": 0.10},
    {"name": "rotating m2=0.1 L2=0.05", "reference": "rotating", "m2": 0.1, "L2": 0.05},
)
QUICK_CASES = (CASES[0], CASES[2])
# Horizons of the measured limit: the point case is affordable over 0.5 s; the rotating limit sits near 1e-6 s
# (1e6 steps per simulated second), so its horizon is short and capped in steps.
HORIZON_S = {"point": 0.5, "rotating": 0.010}
MAX_STEPS = 6000


@dataclass(frozen=True)
class Plan:
    """What one study runs: the cases and variants, the dlqr periods, run length and window, the measured
    limits' horizons, and the worker processes."""
    cases: list
    variants: tuple
    Ts_list: tuple
    duration: float
    window: tuple
    horizons: dict
    workers: int
    quick: bool

    def keys(self) -> list[tuple[int, str]]:
        """(case index, variant) of every entry, cases first."""
        return [(ci, v) for ci in range(len(self.cases)) for v in self.variants]


def plan(cases=None, quick: bool = False, variants=VARIANTS, Ts_list=None, workers: int | None = None) -> Plan:
    """The full study, or the quick one of the tests (`study`'s docstring)."""
    cases = [dict(c) for c in ((QUICK_CASES if quick else CASES) if cases is None else cases)]
    if quick:
        return Plan(cases, tuple(variants), (1e-3, 5e-3) if Ts_list is None else tuple(Ts_list), 2.0, (1.5, 2.0),
                    {"point": 0.1, "rotating": 0.001}, 1 if workers is None else workers, True)
    return Plan(cases, tuple(variants), DLQR_TS if Ts_list is None else tuple(Ts_list), 20.0, WINDOW,
                dict(HORIZON_S), min(2, os.cpu_count() or 1) if workers is None else workers, False)


def case_settings(case: dict, variant: str, **overrides) -> dict:
    """The scenario's settings (scenarios/flex2-<reference>.yaml) for one case and variant."""
    scn = load(f"flex2-{case['reference']}")
    return scn.with_overrides({"m2": float(case["m2"]), "L2": float(case["L2"]), "variant": variant,
                               **overrides}).settings


def published_gain(params: model.Flex2Params) -> np.ndarray:
    """The published K oriented to the variant, exactly as the twin uses it (gains = published)."""
    return gains.design(params, "published")["K"]


def t_samples(case: dict, quick: bool):
    """The times [s] of the reference at which the linear limit looks: t = 0 for the point (it does not move)."""
    if case["reference"] == "point":
        return [0.0]
    return np.linspace(0.0, 20.0, 41 if quick else 201)


def linear_entry(case: dict, variant: str, quick: bool) -> dict:
    """The linear limits of a case and variant: at the reference, at x(0) = 0, and the smaller (both held)."""
    t0, c0 = time.perf_counter(), time.process_time()
    params = model.Flex2Params(m2=case["m2"], L2=case["L2"], variant=variant)
    K = published_gain(params)
    ts = t_samples(case, quick)
    at_ref = linear_zoh_limit(params, K, case["reference"], ts)
    # The first loss of stability over a union of linearisations is the smallest of theirs: the same as
    # linear_zoh_limit(..., ts, extra_states=[x0]) without re-scanning every sample.
    at_start = linear_zoh_limit(params, K, case["reference"], [], extra_states=[np.zeros(8)])
    return {"at_reference": at_ref, "at_start": at_start, "with_start": min(at_ref, at_start),
            "t_samples": len(ts), "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}


def measured_bracket(horizon_s: float, linear: dict) -> tuple[float, float, float]:
    """(horizon, lo, hi) of a measured limit: the bracket ×/÷ 2 around the linear limit, the horizon capped at
    MAX_STEPS steps of the bracket's middle."""
    base = min(linear["with_start"], linear["at_reference"])
    if base <= 0:
        base = 1e-9
    return min(horizon_s, MAX_STEPS * 0.5 * base), 0.5 * base, 2.0 * base


def _measured_task(case: dict, variant: str, horizon_s: float, lo: float, hi: float) -> dict:
    return measure_zoh_limit(case_settings(case, variant), horizon_s, lo, hi)


def _dlqr_task(case: dict, variant: str, Ts: float, duration: float, window) -> dict:
    return dlqr_row(case_settings(case, variant, duration=duration), Ts, window)


def run_tasks(p: Plan, progress) -> tuple[dict, dict, dict]:
    """Every task of the plan: (linear entries, measured limits, dlqr rows), by (case, variant[, Ts])."""
    keys = p.keys()
    with TaskPool(p.workers, len(keys) * (len(p.Ts_list) + 2), progress, "implementability") as pool:
        if progress is not None:
            progress(f"implementability: the zoh study of {len(p.cases)} cases x {len(p.variants)} variants, "
                     f"{pool.progress.total} tasks on {p.workers} process(es) (minutes; `--set "
                     "implementability=false` skips it)...")
        # The longest dlqr runs (smallest Ts, rotating) go first; the linear estimates run meanwhile.
        order = sorted(((ci, v, Ts) for ci, v in keys for Ts in p.Ts_list),
                       key=lambda k: (k[2], p.cases[k[0]]["reference"] != "rotating"))
        dlqr = {k: pool.submit(_dlqr_task, p.cases[k[0]], k[1], k[2], p.duration, p.window) for k in order}
        linear = {(ci, v): pool.run_here(linear_entry, p.cases[ci], v, p.quick) for ci, v in keys}
        measured = {(ci, v): pool.submit(_measured_task, p.cases[ci], v,
                                         *measured_bracket(p.horizons[p.cases[ci]["reference"]], linear[(ci, v)]))
                    for ci, v in keys}
        pool.wait(list(measured.values()) + list(dlqr.values()))
        return linear, {k: f.result() for k, f in measured.items()}, {k: f.result() for k, f in dlqr.items()}


def assemble(p: Plan, linear: dict, measured: dict, dlqr: dict) -> dict:
    """The result: per case and variant its linear and measured limits and its dlqr rows; the plan and costs."""
    result = {"cases": [], "variants": list(p.variants)}
    for ci, case in enumerate(p.cases):
        result["cases"].append({"case": case, "variants": {
            v: {"linear": linear[(ci, v)], "measured": dict(measured[(ci, v)]),
                "dlqr": [dlqr[(ci, v, Ts)] for Ts in p.Ts_list]} for v in p.variants}})
    result["meta"] = {
        "quick": p.quick, "Ts_list": [float(t) for t in p.Ts_list], "duration": p.duration, "window": list(p.window),
        "horizons": p.horizons, "max_steps": MAX_STEPS, "criterion": CRITERION,
        "DLQR_Q": np.diag(gains.DLQR_Q).tolist(), "DLQR_R": np.diag(gains.DLQR_R).tolist(),
        "workers": p.workers, "t_samples_rotating": len(t_samples({"reference": "rotating"}, p.quick)),
        "cpu_linear_s": float(sum(x["cpu_s"] for x in linear.values())),
        "cpu_measured_s": float(sum(x["cpu_s"] for x in measured.values())),
        "cpu_dlqr_s": float(sum(x["cpu_s"] for x in dlqr.values())),
    }
    result["summary"] = summary.summary(result)
    return result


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
    p = plan(cases, quick, variants, Ts_list, workers)
    result = assemble(p, *run_tasks(p, progress))
    result["plot"] = {"file": "implementability.png", "x": "Ts [s]",
                      "panels": plot.plot(result, out_dir / "implementability.png")}
    result["meta"]["wall_s"] = time.perf_counter() - t_start
    (out_dir / "implementability.md").write_text(report.markdown(result))
    (out_dir / "implementability.json").write_text(json.dumps(result, indent=2, default=float, allow_nan=False))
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
