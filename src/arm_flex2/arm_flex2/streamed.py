"""flex2's report of a long recording, stretch by stretch: the memory of one stretch, whatever the run's length.

The recording is read as `CHUNK_S` stretches of simulated time (arm_analysis.recording_chunks); each is read as
flex2 reads a whole run (arm_flex2.analysis.from_recording) and gathered into the window's extremes, the
whole-run peaks and RMS and the currents (arm_analysis.streaming_stats), and into the rows a plot keeps (min and
max of every curve in `PLOT_BINS` runs a stretch). A run of one stretch (the 20 s runs) is analysed whole, as
before, to the last digit. The drive's and the real-time loop's own series (mode=electrical|switching,
clock=realtime) are gathered the same way (arm_analysis.drive.DriveTotals, arm_analysis.loop_timing.LoopTotals);
their twins are run up to arm_sim.twin.LONGEST_TWIN_S.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from arm_analysis.drive import DriveTotals, DriveTrace
from arm_analysis.loop_timing import LoopTotals
from arm_analysis.recording_chunks import Chunked, first_stretch
from arm_analysis.streaming_stats import PeakRms, WindowExtremes, decimation_rows
from arm_flex2.analysis import (ERROR_NAMES, POSITION_COLUMNS, Flex2Recording, add_twins, analyse, analysis_window,
                                compare, from_recording, report_of_run)
from arm_flex2.parameters import plant_k_t
from arm_analysis.recording import NotAnalysable

CHUNK_S = 30.0     # [s] of simulated time a stretch: a 20 s run is one (arm_analysis.system_report.CHUNK_S)
PLOT_BINS = 50     # min/max runs a stretch for the plots: 6 000 over an hour, more than a figure's pixels


class Gathered:
    """What the stretches add up to: the statistics, and the rows of each stretch the plots keep."""

    def __init__(self, window: tuple[float, float], settings: dict):
        self.window = WindowExtremes(window)
        self.errors, self.torque = PeakRms(), PeakRms()
        Ts = float(settings.get("Ts", 1e-3))
        self.drive = DriveTotals(Ts, float(settings.get("current_limit", np.inf)))
        self.loop = LoopTotals(Ts)
        self.rows: list[Flex2Recording] = []
        self.drive_rows: list[DriveTrace] = []
        self.samples = self.duplicates = 0
        self.t_end = np.nan

    def add(self, part: Flex2Recording) -> None:
        e = part.errors
        self.window.add(part.t, e)
        self.errors.add(e)
        self.torque.add(part.motor_torque)
        self.samples += len(part.t)
        self.duplicates += part.duplicates
        self.t_end = float(part.t[-1])
        keep = decimation_rows(np.column_stack([e, part.x[:, 0::2], part.motor_torque]), PLOT_BINS)
        self.rows.append(replace(part, t=part.t[keep], x=part.x[keep], x_ref=part.x_ref[keep],
                                 motor_torque=part.motor_torque[keep], run_info={}, diagnostics=[], drive=None,
                                 loop=None))
        if part.drive is not None:
            self.drive.add(part.drive)
            self.drive_rows.append(_decimated(part.drive))
        if part.loop is not None:
            self.loop.add(part.loop)


def _decimated(trace: DriveTrace) -> DriveTrace:
    keep = decimation_rows(np.column_stack([trace.values[q] for q in sorted(trace.values)]), PLOT_BINS)
    return DriveTrace(trace.t[keep], trace.motors, {q: v[keep] for q, v in trace.values.items()})


def analyse_long(path, window=None, published_of=lambda run_info: None):
    """(report, the Flex2Recording the plots draw) of the recording at `path`: whole when it is one stretch, else
    stretch by stretch (module docstring). `published_of(run_info)`: the published values the run compares with
    (None: none)."""
    part, long = first_stretch(path, CHUNK_S)
    first = from_recording(part, ends_run=not long)
    del part        # its messages: the pass below reads them again
    if not long:
        return analyse(first, window, published_of(first.run_info)), first
    t_first = float(first.t[0])
    settings = first.run_info.get("settings", {})
    chosen = tuple(window) if window is not None else tuple(first.run_info.get("window", (t_first, np.inf)))
    gathered, last = _gather(path, (float(chosen[0]), float(chosen[1])), settings)
    final, note = analysis_window(last.run_info, t_first, gathered.t_end, window)
    if note:   # the run ends before the window: its last quarter, in a second pass
        gathered, last = _gather(path, final, settings)
    return _report(gathered, last, final, note, published_of(last.run_info)), _plotted(gathered, last)


def _gather(path, window, settings: dict) -> tuple[Gathered, Flex2Recording]:
    """One pass: every stretch gathered; the last one read (its statuses are the run's)."""
    gathered, last = Gathered(window, settings), None
    passing = Chunked(path, CHUNK_S)
    for part in passing:
        if not part.has("/joint_states"):
            continue
        last = from_recording(part, ends_run=not passing.more)
        if len(last.t):
            gathered.add(last)
    return gathered, last


def _report(g: Gathered, last: Flex2Recording, window, note: str, published: dict | None) -> dict:
    if g.window.signed is None:
        raise NotAnalysable(f"{last.path}: no samples in the window [{window[0]}, {window[1]}] s")
    errors = {name: {"max_abs": float(abs(g.window.signed[k])), "signed": float(g.window.signed[k])}
              for k, name in enumerate(ERROR_NAMES)}
    settings = last.run_info.get("settings", {})
    k_t = plant_k_t(settings)
    currents = {"peak_abs_A": [float(v) for v in g.torque.peak / k_t],
                "steady_A": [float(v) for v in g.torque.last / k_t],
                "note": "motor current at the start of each step; in policy mode the drive's current varies within "
                        "the step"}
    rms = g.errors.rms()
    whole = {"peak_abs": {ERROR_NAMES[c]: float(g.errors.peak[c]) for c in POSITION_COLUMNS},
             "rms": {ERROR_NAMES[c]: float(rms[c]) for c in POSITION_COLUMNS}}
    last.duplicates = g.duplicates
    report = report_of_run(last, window, note, errors, currents, whole, g.samples)
    add_twins(report, settings, g.drive.report() if g.drive.steps else None,
              g.loop.report(last.diagnostics) if g.loop.steps else None)
    if published and not note:
        report["published"] = compare(errors, published)
    return report


def _plotted(g: Gathered, last: Flex2Recording) -> Flex2Recording:
    """The rows the plots keep, of every stretch, as one recording."""
    rows = g.rows
    return Flex2Recording(np.concatenate([r.t for r in rows]), np.concatenate([r.x for r in rows]),
                          np.concatenate([r.x_ref for r in rows]), np.concatenate([r.motor_torque for r in rows]),
                          last.run_info, last.diagnostics, last.design, last.truncated, last.truncation_reason,
                          g.duplicates, last.path, _joined(g.drive_rows))


def _joined(traces: list[DriveTrace]) -> DriveTrace | None:
    if not traces:
        return None
    return DriveTrace(np.concatenate([d.t for d in traces]), traces[0].motors,
                      {q: np.concatenate([d.values[q] for d in traces]) for q in traces[0].values})
