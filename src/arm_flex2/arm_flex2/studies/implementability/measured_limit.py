"""The measured largest stable zoh period of the published K: bisection on the stack's numpy twin
(`arm_common.system.simulate`, bit-identical to a lockstep ROS run) with command = zoh, gains = published,
controller = pd, over a finite horizon.

A probe is one twin run at a period Ts. It is unstable (`CRITERION`) when the twin reports a divergence, or when
its largest position error |x_i − x̃_i| (i = 1, 3, 5, 7) over the last `TAIL_FRACTION` of the horizon exceeds
`GROWTH_FACTOR` times that of a period checked stable first: a slower instability needs a longer horizon.
"""
from __future__ import annotations

import math
import time

import numpy as np

from arm_common.system import simulate
from arm_flex2.analysis import POSITION_COLUMNS

GROWTH_FACTOR = 10.0     # unstable if the tail's error exceeds 10× the stable run's
TAIL_FRACTION = 0.10     # the tail: the horizon's last 10 %
CRITERION = (f"unstable = the twin reports diverged_at (|x| > 1e4 or non-finite), or max |x_i − x̃_i| "
             f"(i = 1, 3, 5, 7) over the last {TAIL_FRACTION:.0%} of the horizon exceeds "
             f"{GROWTH_FACTOR:g}× its value on the bracket's stable end (a Ts checked stable first)")


def zoh_published_settings(settings: dict, Ts: float, horizon_s: float) -> dict:
    """`settings` as a plain sampled loop of the published K (pd, one sub-step) at Ts over the horizon [s]."""
    return {**settings, "command": "zoh", "gains": "published", "controller": "pd", "substeps": 1,
            "Ts": float(Ts), "duration": float(horizon_s)}


def probe_zoh(settings: dict, Ts: float, horizon_s: float) -> dict:
    """One zoh run with the published K over the horizon: divergence and the tail's max position error [rad]."""
    t0, c0 = time.perf_counter(), time.process_time()
    run = simulate("flex2", zoh_published_settings(settings, Ts, horizon_s))
    e = np.abs(run.x - run.extra["x_ref"])[:, POSITION_COLUMNS]
    tail = e[int((1.0 - TAIL_FRACTION) * (len(e) - 1)):]
    finite = np.all(np.isfinite(tail))
    return {"Ts": float(Ts), "steps": int(len(run.t) - 1), "diverged_at": run.diverged_at,
            "tail_max_abs_error": float(tail.max()) if finite else None,
            "peak_current": float(np.abs(run.current).max()) if np.all(np.isfinite(run.current)) else None,
            "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}


def unstable(probe: dict, stable_metric: float) -> bool:
    """A probe's verdict by `CRITERION`, against the tail error of the bracket's stable end."""
    if probe["diverged_at"] is not None or probe["tail_max_abs_error"] is None:
        return True
    return probe["tail_max_abs_error"] > GROWTH_FACTOR * max(stable_metric, 1e-12)


def _stable_start(probe, lo: float, max_expand: int) -> tuple[float, dict]:
    """`lo` halved until its probe neither diverges nor ends non-finite: (that period, its probe)."""
    ref = probe(lo)
    for _ in range(max_expand):
        if ref["diverged_at"] is None and ref["tail_max_abs_error"] is not None:
            return lo, ref
        lo /= 2.0
        ref = probe(lo)
    raise RuntimeError(f"no stable Ts found down to {lo:.3g} s")


def _unstable_end(probe, lo: float, hi: float, stable_metric: float, max_expand: int) -> tuple[float, float]:
    """`hi` doubled (the old `hi` becoming the stable end) until its probe is unstable: the bracket (lo, hi)."""
    for _ in range(max_expand):
        if unstable(probe(hi), stable_metric):
            return lo, hi
        lo, hi = hi, 2.0 * hi
    raise RuntimeError(f"still stable at {hi:.3g} s")


def measure_zoh_limit(settings: dict, horizon_s: float, lo: float, hi: float, rel_tol: float = 0.02,
                      max_expand: int = 6) -> dict:
    """The bisection of `measured_zoh_limit` with its record: every probe, the bracket and the criterion.

    `lo` must end up stable and `hi` unstable: each is moved by factors of 2 (at most `max_expand` times)
    until it is. The stable reference metric is that of the final `lo` of this expansion.
    """
    probes = []

    def probe(Ts):
        probes.append(probe_zoh(settings, Ts, horizon_s))
        return probes[-1]

    lo, ref = _stable_start(probe, lo, max_expand)
    stable_metric = ref["tail_max_abs_error"]
    lo, hi = _unstable_end(probe, lo, hi, stable_metric, max_expand)
    while hi / lo > 1.0 + rel_tol:
        mid = math.sqrt(lo * hi)
        if unstable(probe(mid), stable_metric):
            hi = mid
        else:
            lo = mid
    return {"limit": lo, "first_unstable": hi, "horizon_s": float(horizon_s),
            "steps_at_limit": int(round(horizon_s / lo)), "stable_metric": stable_metric,
            "criterion": CRITERION, "probes": probes,
            "wall_s": float(sum(p["wall_s"] for p in probes)),
            "cpu_s": float(sum(p["cpu_s"] for p in probes))}


def measured_zoh_limit(settings: dict, horizon_s: float, lo: float, hi: float) -> float:
    """Largest zoh period [s] at which the stack with the published K (controller pd) stays stable over
    `horizon_s` (criterion: `CRITERION`), by log-scale bisection between a stable `lo` and an unstable `hi`
    to 2 %. It is the limit over that horizon only: a slower instability would need a longer run."""
    return measure_zoh_limit(settings, horizon_s, lo, hi)["limit"]
