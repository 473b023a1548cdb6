"""The cost of a real-time run (`clock=realtime`), from its recording: latency classes, the step period's
jitter, and the control errors beside those of the deterministic lockstep run of the same settings.

`timing_report` reads a whole trace; `LoopTotals` gathers the same figures stretch by stretch (a long run), in
memory that does not grow with the run: its percentiles come from counts in `Quantiles.BIN_S` bins.
"""
from __future__ import annotations

import math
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


def sim_counts(diagnostics: list) -> dict:
    """The sim's count of each class of command (its last /diagnostics status)."""
    sim = last_status_values(diagnostics, "sim")
    return {c: int(sim.get(f"rt_{c}", 0)) for c in CLASSES}


def timing_report(trace: LoopTrace, Ts: float, diagnostics: list) -> dict:
    """The loop's figures: the sim's counts of each class of command (its last /diagnostics status), the held
    steps, the latency's and the tick lateness's percentiles, the period's spread about Ts [s], and the
    real-time factor Ts / mean(period)."""
    steps = len(trace.t)
    counts = sim_counts(diagnostics)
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


class Quantiles:
    """Percentiles of a series gathered in parts: counts in BIN_S bins over [0, RANGE_S) and one bin above, the
    exact extremes. A percentile is numpy's linear one between its order statistics, each its bin's centre (the
    least and the greatest exact): within BIN_S / 2 of numpy's over the whole series for values in [0, RANGE_S)
    (beyond, the maximum); 8 MB whatever the length."""

    BIN_S = 1e-7      # [s]
    RANGE_S = 0.1     # [s]: latencies and lateness of a loop at Ts ≤ 0.1 s

    def __init__(self):
        self.bins = round(self.RANGE_S / self.BIN_S)
        self.counts = np.zeros(self.bins + 1, np.int64)   # the last one: RANGE_S and beyond
        self.n = 0
        self.min, self.max = math.inf, -math.inf

    def add(self, values: np.ndarray) -> None:
        """More values [s]; NaN (not measured) is left out."""
        v = values[np.isfinite(values)]
        if not len(v):
            return
        index = np.clip(np.floor(v / self.BIN_S), 0, self.bins).astype(np.int64)
        self.counts += np.bincount(index, minlength=self.bins + 1)
        self.n += len(v)
        self.min, self.max = min(self.min, float(v.min())), max(self.max, float(v.max()))

    def percentile(self, q: float) -> float:
        """The q-th percentile (0 ≤ q ≤ 100) of the values added; NaN when there are none."""
        if not 0 <= q <= 100:
            raise ValueError(f"q = {q} is invalid: allowed 0 to 100")
        if not self.n:
            return math.nan
        rank = (self.n - 1) * q / 100
        below = math.floor(rank)
        cumulative = np.cumsum(self.counts)
        lo, hi = self._order_statistic(cumulative, below), self._order_statistic(cumulative, math.ceil(rank))
        return lo + (rank - below) * (hi - lo)

    def _order_statistic(self, cumulative: np.ndarray, j: int) -> float:
        """The j-th smallest value (from 0), as its bin's centre within the exact extremes (which are exact)."""
        if j <= 0 or j >= self.n - 1:
            return self.min if j <= 0 else self.max
        b = int(np.searchsorted(cumulative, j, side="right"))
        if b >= self.bins:
            return self.max
        return min(max((b + 0.5) * self.BIN_S, self.min), self.max)


class LoopTotals:
    """timing_report's figures over the stretches of a long run: counts, the period's sums about Ts, extremes,
    and the percentiles' Quantiles. The report says its percentiles' resolution (`percentile_bin_s`)."""

    def __init__(self, Ts: float):
        self.Ts = Ts
        self.steps = self.held = 0
        self.latency, self.tick_late, self.deviation = Quantiles(), Quantiles(), Quantiles()
        self.periods, self.about_ts, self.about_ts_sq = 0, 0.0, 0.0   # Σ (period − Ts), Σ (period − Ts)²
        self.period_min, self.period_max = math.inf, -math.inf

    def add(self, trace: LoopTrace) -> None:
        self.steps += len(trace.t)
        self.held += int(np.sum(trace.held))
        self.latency.add(trace.latency_s)
        self.tick_late.add(trace.tick_late_s)
        period = trace.period_s[np.isfinite(trace.period_s)]
        self.deviation.add(np.abs(period - self.Ts))
        if len(period):
            d = period - self.Ts
            self.periods += len(period)
            self.about_ts += float(np.sum(d))
            self.about_ts_sq += float(np.sum(d ** 2))
            self.period_min, self.period_max = min(self.period_min, float(period.min())), max(
                self.period_max, float(period.max()))

    def report(self, diagnostics: list) -> dict:
        counts, steps, nan = sim_counts(diagnostics), self.steps, math.nan
        mean_d = self.about_ts / self.periods if self.periods else nan
        mean = self.Ts + mean_d
        std = math.sqrt(max(self.about_ts_sq / self.periods - mean_d ** 2, 0.0)) if self.periods else nan
        return {
            "Ts": self.Ts,
            "steps": steps,
            "counts": counts,
            "fractions": {c: counts[c] / steps if steps else nan for c in CLASSES},
            "held_steps": self.held,
            "latency_s": {"median": self.latency.percentile(50), "p99": self.latency.percentile(99),
                          "max": self.latency.percentile(100)},
            "period_s": {"mean": mean, "std": std, "min": self.period_min if self.periods else nan,
                         "max": self.period_max if self.periods else nan},
            "tick_late_s": {"p99": self.tick_late.percentile(99), "max": self.tick_late.percentile(100)},
            "period_deviation_s": {"p99": self.deviation.percentile(99), "max": self.deviation.percentile(100)},
            "realtime_factor": self.Ts / mean if self.periods else nan,
            "percentile_bin_s": Quantiles.BIN_S,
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
