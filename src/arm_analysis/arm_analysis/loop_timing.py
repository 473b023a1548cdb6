"""The cost of a real-time run (`clock=realtime`), from its recording: latency classes, the step period's
jitter, and the control errors beside those of the deterministic lockstep run of the same settings."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arm_analysis.recording import Series, last_status_values

CLASSES = ("on_time", "late", "too_late", "lost")


@dataclass
class LoopTrace:
    t: np.ndarray           # s, the step each row ends
    latency_s: np.ndarray   # its command's latency (NaN: not there by the tick)
    tick_late_s: np.ndarray
    period_s: np.ndarray
    held: np.ndarray        # bool: the step ran on the previous command


def loop_trace(timing: Series) -> LoopTrace | None:
    """The /arm/loop_timing series (labelled entries, values in effort), or None in a lockstep run."""
    if not len(timing):
        return None
    latency, tick_late, period, held = timing.columns("effort", ("latency_s", "tick_late_s", "period_s", "held")).T
    return LoopTrace(timing.t, latency, tick_late, period, held > 0.5)


def timing_report(trace: LoopTrace, Ts: float, diagnostics: list) -> dict:
    """The loop's figures: the sim's counts of each class of command (its last /diagnostics status), the held
    steps, the latency's and the tick lateness's percentiles, the period's spread about Ts [s], and the
    real-time factor Ts / mean(period)."""
    sim = last_status_values(diagnostics, "sim")
    steps = len(trace.t)
    counts = {c: int(sim.get(f"rt_{c}", 0)) for c in CLASSES}
    period = trace.period_s[np.isfinite(trace.period_s)]
    arrived = trace.latency_s[np.isfinite(trace.latency_s)]
    pct = lambda a, q: float(np.percentile(a, q)) if len(a) else float("nan")   # noqa: E731
    return {
        "Ts": Ts,
        "steps": steps,
        "counts": counts,
        "fractions": {c: counts[c] / steps if steps else float("nan") for c in CLASSES},
        "held_steps": int(np.sum(trace.held)),
        "latency_s": {"median": pct(arrived, 50), "p99": pct(arrived, 99), "max": pct(arrived, 100)},
        "period_s": {"mean": float(np.mean(period)) if len(period) else float("nan"),
                     "std": float(np.std(period)) if len(period) else float("nan"),
                     "min": pct(period, 0), "max": pct(period, 100)},
        "tick_late_s": {"p99": pct(trace.tick_late_s, 99), "max": pct(trace.tick_late_s, 100)},
        # The tick jitter: how far a step's period strays from Ts.
        "period_deviation_s": {"p99": pct(np.abs(period - Ts), 99), "max": pct(np.abs(period - Ts), 100)},
        # Simulated over wall time: below 1 when the sim cannot tick at 1/Ts.
        "realtime_factor": Ts / float(np.mean(period)) if len(period) else float("nan"),
    }


def markdown(timing: dict) -> str:
    """The loop's paragraph: the commands' classes, the latency, the step period and the real-time factor."""
    Ts, c, f = timing["Ts"], timing["counts"], timing["fractions"]
    ms = {name: {k: 1e3 * v for k, v in timing[name].items()} for name in ("latency_s", "period_s", "tick_late_s")}
    latency, period = ms["latency_s"], ms["period_s"]
    classes = (f"Real-time loop (Ts = {Ts:g} s, {timing['steps']} steps): commands on time (≤ 0.2·Ts) "
               f"{c['on_time']} ({100 * f['on_time']:.1f} %), late (≤ Ts) {c['late']} ({100 * f['late']:.1f} %), "
               f"too late (> Ts) {c['too_late']} ({100 * f['too_late']:.1f} %), lost {c['lost']}; "
               f"{timing['held_steps']} steps ran on the previous command.")
    pace = (f"Latency median {latency['median']:.3f} ms, p99 {latency['p99']:.3f} ms, max {latency['max']:.3f} ms. "
            f"Step period mean {period['mean']:.4f} ms, jitter (std) {period['std']:.4f} ms, range "
            f"{period['min']:.3f}–{period['max']:.3f} ms; tick lateness p99 {ms['tick_late_s']['p99']:.3f} ms; "
            f"simulated time ran at {timing['realtime_factor']:.3g}× the wall clock.")
    return "\n".join([classes, "", pace])
