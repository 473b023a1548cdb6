"""flex1's report of a long recording, stretch by stretch: the memory of one stretch, whatever the run's length.

The recording is read as `CHUNK_S` stretches of simulated time (arm_analysis.recording_chunks); each is read as
flex1 reads a whole run (arm_flex1.analysis.from_recording) and its samples in the window gathered: the step
metrics of the link (arm_analysis.step_stream), the held current's peak and RMS, the final values, the peak
twist, the loop's timing (arm_analysis.loop_timing.LoopTotals); and the rows a plot keeps (min and max of every
curve in `PLOT_BINS` runs a stretch). Each stretch's window samples are read after the previous stretch's last
one, so a current held across a join counts over its whole step, as it does over the whole run. A run of one
stretch (the 20 s runs and shorter) is analysed whole, to the last digit.
"""
from __future__ import annotations

import math

import numpy as np

from arm_analysis.loop_timing import LoopTotals, loop_trace
from arm_analysis.recording_chunks import Chunked, first_stretch
from arm_analysis.step_stream import StepStream
from arm_analysis.streaming_stats import decimation_rows
from arm_common.errors import ArmError
from arm_flex1.analysis import (Flex1Run, analyse, from_recording, in_window, lockstep_step, loop_ts, report_of_run,
                              run_window)

CHUNK_S = 30.0     # [s] of simulated time a stretch (arm_analysis.system_report.CHUNK_S)
PLOT_BINS = 50     # min/max runs a stretch for the plot


class Gathered:
    """The window's statistics so far, and the rows of each stretch the plot keeps."""

    def __init__(self, window: tuple[float, float], setpoint: float, Ts: float):
        self.window, self.setpoint = window, setpoint
        self.step = None                  # a StepStream, once the window's first sample is off the set point
        self.samples = self.states = 0
        self.window_t0 = math.nan         # the first window sample's time
        self.held_peak, self.held_squares = -math.inf, 0.0
        self.twist = -math.inf
        self.tail: list[tuple[float, float, float]] = []   # the last two window samples (t, q1, current)
        self.loop = LoopTotals(Ts)
        self.rows: list[Flex1Run] = []

    def add(self, run: Flex1Run) -> None:
        self.states += len(run.t)
        keep = decimation_rows(np.column_stack([run.q, run.current]), PLOT_BINS)
        # the rows alone: the stretch's recording (its messages) is not kept
        self.rows.append(Flex1Run(run.t[keep], run.q[keep], run.current[keep], run.setpoint, None))
        trace = loop_trace(run.rec.topic("/arm/loop_timing")) if run.rec.has("/arm/loop_timing") else None
        if trace is not None:
            self.loop.add(trace)
        mask = in_window(run.t, self.window)
        if mask.any():
            self._window_samples(run.t[mask], run.q[mask], run.current[mask])

    def _window_samples(self, t: np.ndarray, q: np.ndarray, current: np.ndarray) -> None:
        if not self.samples:
            self.window_t0 = float(t[0])
            self.step = StepStream(self.setpoint) if q[0, 0] != self.setpoint else None
        if self.step is not None:
            self.step.add(t, q[:, 0])
        self.twist = max(self.twist, float(np.max(np.abs(q[:, 0] - q[:, 1]))))
        self.samples += len(t)
        before = self.tail
        self.tail = (before + [(float(tk), float(q1), float(ik)) for tk, q1, ik in
                               zip(t[-2:], q[-2:, 0], current[-2:])])[-2:]
        if before:                        # the previous window sample holds its current up to this stretch's first
            t, current = np.concatenate([[before[-1][0]], t]), np.concatenate([[before[-1][2]], current])
        held = current[:-1]
        if len(held):
            self.held_peak = max(self.held_peak, float(np.fmax.reduce(np.abs(held), initial=-math.inf)))
            self.held_squares += float(np.sum(held ** 2 * np.diff(t)))

    def step_report(self, i_star: float) -> dict:
        """arm_flex1.analysis.step_response's figures over the window's samples."""
        m = self.step.metrics() if self.step is not None else None
        nan = math.nan
        (_, _, final_current), (t_end, q1_end, _) = self.tail
        return {"setpoint_rad": self.setpoint, "overshoot_pct": m.overshoot_pct if m else nan,
                "rise_s": m.rise_time if m else nan, "settling_s": m.settling_time if m else nan,
                "final_error_rad": float(q1_end - self.setpoint),
                "peak_current_a": self.held_peak if self.held_peak > -math.inf else nan,
                "rms_current_a": math.sqrt(self.held_squares / (t_end - self.window_t0)),
                "final_current_a": final_current, "i_star_a": i_star}

    def plotted(self, last: Flex1Run) -> Flex1Run:
        rows = self.rows
        return Flex1Run(np.concatenate([r.t for r in rows]), np.concatenate([r.q for r in rows]),
                        np.concatenate([r.current for r in rows]), last.setpoint, last.rec)


def analyse_long(path, window=None) -> tuple[dict, Flex1Run]:
    """(report, the Flex1Run the plot draws) of the recording at `path`: whole when it is one stretch, else
    stretch by stretch (module docstring)."""
    part, long = first_stretch(path, CHUNK_S)
    first = from_recording(part)
    del part
    if not long:
        return analyse(first, window), first
    chosen = run_window(first.rec, float(first.t[0]), math.inf, window)
    gathered, last = _gather(path, chosen, first.setpoint, loop_ts(first.rec))
    final = (chosen[0], min(chosen[1], float(last.t[-1])))
    if gathered.samples < 2:
        raise ArmError(f"{path}: fewer than two states in the window {list(final)} s")
    rec = last.rec
    i_star = float((rec.design or {}).get("i_star", math.nan))
    report = report_of_run(rec, final, gathered.step_report(i_star), gathered.twist, gathered.samples,
                           gathered.states)
    if gathered.loop.steps:
        report["realtime"] = {"timing": gathered.loop.report(rec.diagnostics),
                              "lockstep_step": lockstep_step(rec.settings, final, last.setpoint, i_star)}
    return report, gathered.plotted(last)


def _gather(path, window, setpoint: float, Ts: float) -> tuple[Gathered, Flex1Run]:
    gathered, last = Gathered(window, setpoint, Ts), None
    for part in Chunked(path, CHUNK_S):
        if not part.has("/joint_states"):
            continue
        last = from_recording(part)
        if len(last.t):
            gathered.add(last)
    return gathered, last
