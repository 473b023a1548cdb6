"""The report of a long run of an arm from a URDF, stretch by stretch: the memory of one stretch, whatever the
run's length.

The recording is read as `CHUNK_S` stretches of simulated time (arm_analysis.recording_chunks); each is read as
a whole run is (arm_urdf.analysis.from_recording) and gathered into what the report states (`Gathered`): per link
the error's largest magnitude, its sum of squares, its last value; per motor the peak, the held current's
Σ i² Δt and the time at its limit, each step paired with the next one across the stretches' edges; per spring
its largest twist. The largest values and the times are the whole run's exactly, the RMS within the rounding of
its sums. The plots keep the rows of each curve's min and max in `PLOT_BINS` runs a stretch. A run of one
stretch (every run of a few seconds) is analysed whole, as before.
"""
from __future__ import annotations

import math

import numpy as np

from arm_analysis.recording import NotAnalysable
from arm_analysis.recording_chunks import chunks, first_stretch
from arm_analysis.streaming_stats import WINDOW_SLACK, decimation_rows
from arm_urdf.analysis import UrdfRun, analyse, from_recording, motor_limits, report_of_parts

CHUNK_S = 30.0     # [s] of simulated time a stretch (arm_analysis.system_report.CHUNK_S)
PLOT_BINS = 50     # min/max runs a stretch for the plots


class LinkErrors:
    """Per link, over the samples with a reference: max |e|, e at it (the earliest on a tie), Σ e², n, the last e."""

    def __init__(self, links: int):
        self.peak = np.full(links, -np.inf)
        self.signed = np.full(links, math.nan)
        self.squares, self.count = np.zeros(links), np.zeros(links, dtype=int)
        self.final = np.full(links, math.nan)

    def add(self, e: np.ndarray) -> None:
        """One stretch's errors (n, links) in the window; NaN where a sample had no reference."""
        for j in range(e.shape[1]):
            paired = e[np.isfinite(e[:, j]), j]
            if not paired.size:
                continue
            k = int(np.argmax(np.abs(paired)))
            if abs(paired[k]) > self.peak[j]:   # strictly: on a tie the earlier sample stays
                self.peak[j], self.signed[j] = abs(paired[k]), paired[k]
            self.squares[j] += float(np.sum(paired ** 2))
            self.count[j] += paired.size
            self.final[j] = paired[-1]

    def report(self, names) -> dict:
        return {name: {"max_abs": float(self.peak[j]) if self.count[j] else math.nan,
                       "signed": float(self.signed[j]),
                       "rms": float(math.sqrt(self.squares[j] / self.count[j])) if self.count[j] else math.nan,
                       "final": float(self.final[j])} for j, name in enumerate(names)}


class HeldCurrents:
    """Per motor, the current held from each sample in the window to the next: the peak |i| of the samples that
    have a next one, Σ i² Δt, and the time at the limit; the last sample waits for the next stretch's first."""

    def __init__(self, limits: np.ndarray):
        self.limits = limits
        self.peak = np.full(len(limits), math.nan)
        self.squares_dt, self.at_limit = np.zeros(len(limits)), np.zeros(len(limits))
        self.t_first = self.previous = None

    def add(self, t: np.ndarray, held: np.ndarray) -> None:
        """One stretch's samples in the window: times (n,) and currents (n, motors)."""
        if not len(t):
            return
        if self.previous is not None:
            t, held = np.concatenate([[self.previous[0]], t]), np.vstack([self.previous[1], held])
        else:
            self.t_first = float(t[0])
        self.previous = (t[-1], held[-1:])
        if len(t) < 2:
            return
        h, dt = held[:-1], np.diff(t)
        for k in range(h.shape[1]):
            finite = np.abs(h[np.isfinite(h[:, k]), k])
            if finite.size:
                self.peak[k] = np.fmax(self.peak[k], finite.max())
            self.squares_dt[k] += float(np.sum(np.nan_to_num(h[:, k]) ** 2 * dt))
            if np.isfinite(self.limits[k]):
                self.at_limit[k] += float(np.sum(dt[np.abs(h[:, k]) >= self.limits[k]]))

    def report(self, names) -> dict:
        span = float(self.previous[0]) - self.t_first if self.previous is not None else 0.0
        return {name: {"peak_abs": float(self.peak[k]),
                       "rms": float(math.sqrt(self.squares_dt[k] / span)) if span > 0 else math.nan,
                       "at_limit_s": float(self.at_limit[k])} for k, name in enumerate(names)}


class Gathered:
    """What the stretches add up to, over the window asked for (clipped to the run at the end)."""

    def __init__(self, first: UrdfRun, window: tuple[float, float], motor_links: dict):
        self.window = window
        self.errors = LinkErrors(first.links)
        self.currents = HeldCurrents(motor_limits(first.rec.node("current_driver"), first.motors))
        index = {name: j for j, name in enumerate(first.joints)}
        self.springs = {rotor: (index[rotor], index[link]) for rotor, link in motor_links.items()
                        if rotor in index and link in index}
        self.twist = dict.fromkeys(self.springs, -math.inf)
        self.samples = self.steps = 0
        self.t_first = self.t_last = None
        self.rows: list[UrdfRun] = []

    def add(self, part: UrdfRun) -> None:
        t = part.t
        self.steps += len(t)
        self.t_first = float(t[0]) if self.t_first is None else self.t_first
        self.t_last = float(t[-1])
        inside = (t >= self.window[0] - WINDOW_SLACK) & (t <= self.window[1] + WINDOW_SLACK)
        self.samples += int(inside.sum())
        position = part.position[inside]
        self.errors.add((position - part.reference[inside])[:, :part.links])
        self.currents.add(t[inside], part.current[inside])
        for rotor, (r, q) in self.springs.items():
            if len(position):
                self.twist[rotor] = max(self.twist[rotor], float(np.max(np.abs(position[:, r] - position[:, q]))))
        keep = decimation_rows(np.column_stack([part.position - part.reference, part.current]), PLOT_BINS)
        # the rows alone: the stretch's recording (its messages) is not kept
        self.rows.append(UrdfRun(t[keep], part.position[keep], part.reference[keep], part.current[keep],
                                 part.joints, part.motors, part.links, None))


def analyse_long(path, window=None) -> tuple[dict, UrdfRun]:
    """(report, the UrdfRun the plots draw) of the recording at `path`: whole when it is one stretch, else
    stretch by stretch (module docstring)."""
    part, long = first_stretch(path, CHUNK_S)
    first = from_recording(part)
    if not long:
        return analyse(first, window), first
    asked = (first.rec.window or (0.0, math.inf)) if window is None else tuple(window)
    gathered = Gathered(first, (float(asked[0]), float(asked[1])), (first.rec.design or {}).get("motor_links", {}))
    del part, first   # its messages: the pass below reads them again
    last = None
    for stretch in chunks(path, CHUNK_S):
        if stretch.has("/joint_states"):
            last = from_recording(stretch)
            gathered.add(last)
    return _report(gathered, last), _plotted(gathered, last)


def _report(g: Gathered, last: UrdfRun) -> dict:
    window = (max(g.window[0], g.t_first), min(g.window[1], g.t_last))
    if g.samples < 2:
        raise NotAnalysable(f"{last.rec.path}: fewer than two states in the window {list(window)} s")
    return report_of_parts(last, window, g.errors.report(last.joints[:last.links]), g.currents.report(last.motors),
                           dict(g.twist), g.samples, g.steps)


def _plotted(g: Gathered, last: UrdfRun) -> UrdfRun:
    """The rows the plots keep, of every stretch, as one run."""
    rows = g.rows
    return UrdfRun(np.concatenate([r.t for r in rows]), np.concatenate([r.position for r in rows]),
                   np.concatenate([r.reference for r in rows]), np.concatenate([r.current for r in rows]),
                   last.joints, last.motors, last.links, last.rec)
