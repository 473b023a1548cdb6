"""Error analysis of a flex2 recording: reads only the MCAP (ours or `ros2 bag record`'s).

States (/joint_states) and references (/arm/reference) are paired by header stamp. Errors are reported in
the reading the published tables need (`ERROR_READING`, see docs/flex2-model.md): e_i = x_i − x̃_i.
The text defines e = x̃ − x, but Table 3 is reproduced only with the opposite sign; this is the one place
that reading lives. The windowed statistic of Tables 3–7 is, for each e_i, the value (with its sign) at the
sample of largest |e_i| in the window.
"""
from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from arm_analysis import drive as drive_analysis, loop_timing as loop_timing_analysis
from arm_analysis.recording import NotAnalysable, Recording, as_recording, last_status_values
from arm_flex2.parameters import plant_k_t
from arm_flex2.model import JOINT_NAMES
from arm_sim.twin import LONGEST_TWIN_S

ERROR_READING = "x - x_ref"          # the published tables' sign (the printed definition is x_ref − x)
ERROR_SIGN = +1.0                    # e = ERROR_SIGN · (x − x̃)
ERROR_NAMES = tuple(f"e{i}" for i in range(1, 9))
POSITION_ERRORS = ("e1", "e3", "e5", "e7")
POSITION_COLUMNS = tuple(ERROR_NAMES.index(n) for n in POSITION_ERRORS)   # their columns in x: 0, 2, 4, 6
MOTORS = ("motor1", "motor2")


@dataclass
class Flex2Recording:
    t: np.ndarray                 # s, stamps where both state and reference exist
    x: np.ndarray                 # (n, 8)
    x_ref: np.ndarray             # (n, 8)
    motor_torque: np.ndarray      # (n, 2) N·m, k_t·U at each step's start
    run_info: dict
    diagnostics: list
    design: dict | None
    truncated: bool
    truncation_reason: str
    duplicates: int
    path: Path = field(default=Path("."))
    drive: drive_analysis.DriveTrace | None = None   # mode=electrical|switching: the drive's own series
    loop: loop_timing_analysis.LoopTrace | None = None   # clock=realtime: each step's timing

    @property
    def errors(self) -> np.ndarray:
        return ERROR_SIGN * (self.x - self.x_ref)


def _state(series, pos: str, vel: str, what: str) -> np.ndarray:
    """(n, 8): (position, velocity) per joint in flex2's state order, by joint name."""
    p, v = series.columns(pos, JOINT_NAMES, what), series.columns(vel, JOINT_NAMES, what)
    x = np.empty((len(series), 8))
    x[:, 0::2], x[:, 1::2] = p, v
    return x


def from_recording(rec: Recording, ends_run: bool = True) -> Flex2Recording:
    """flex2's reading of a recording: the state x and the reference x̃ at the stamps both have. `ends_run`: the
    recording's last state is the run's final one, which starts no step (False for a long run's earlier
    stretches, whose last state does start one)."""
    if not rec.has("/joint_states"):
        raise NotAnalysable(f"{rec.path}: no /joint_states in the recording")
    states = rec.joint_states
    x = _state(states, "position", "velocity", "/joint_states")
    torque = states.columns("effort", MOTORS, "/joint_states")
    ref = rec.reference if rec.has("/arm/reference") else None
    x_ref = _state(ref, "position", "velocity", "/arm/reference") if ref is not None else np.zeros((0, 8))
    ref_stamps = ref.stamps_ns if ref is not None else np.zeros(0, np.int64)
    common, i_state, i_ref = np.intersect1d(states.stamps_ns, ref_stamps, return_indices=True)
    t_end_ns = int(states.stamps_ns[-1]) if ends_run else np.iinfo(np.int64).max
    drive = drive_analysis.drive_trace(rec.topic("/arm/drive"), t_end_ns) if rec.has("/arm/drive") else None
    loop = loop_timing_analysis.loop_trace(rec.topic("/arm/loop_timing")) if rec.has("/arm/loop_timing") else None
    return Flex2Recording(common / 1e9, x[i_state], x_ref[i_ref], torque[i_state], rec.run_info, rec.diagnostics,
                          rec.design, rec.truncated, rec.truncation_reason, states.duplicates, rec.path, drive, loop)


def load_recording(source) -> Flex2Recording:
    """flex2's reading of the recording at a path (a bag directory or a .mcap), or of a loaded Recording."""
    return from_recording(as_recording(source))


def windowed_extremes(t: np.ndarray, e: np.ndarray, window: tuple[float, float]) -> dict:
    """For each column: max |e| in the window and the signed value at that sample (Tables 3–7)."""
    t0, t1 = window
    mask = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    if not mask.any():
        raise NotAnalysable(f"no samples in the window [{t0}, {t1}] s (recording spans "
                         f"{t[0] if len(t) else float('nan'):.3f}–{t[-1] if len(t) else float('nan'):.3f} s)")
    ew = e[mask]
    i = np.argmax(np.abs(ew), axis=0)
    return {name: {"max_abs": float(abs(ew[i[k], k])), "signed": float(ew[i[k], k])}
            for k, name in enumerate(ERROR_NAMES)}


def analysis_window(run_info: dict, t_first: float, t_end: float, window=None) -> tuple[tuple[float, float], str]:
    """The window [s] to analyse (the run's own unless given, else the whole run [t_first, t_end]), cut at the
    run's end, and a note when the run ends before it starts: a run shorter than the published window (a short
    test run) is analysed over its last quarter."""
    if window is None:
        window = tuple(run_info.get("window", (t_first, t_end)))
    if float(window[0]) >= t_end:
        note = f"the run ends at {t_end:g} s, before the window {list(window)}: last quarter used"
        return (0.75 * t_end, t_end), note
    return (float(window[0]), min(float(window[1]), t_end)), ""


def currents(rec: Flex2Recording, settings: dict) -> dict:
    """The motor currents [A]: the recorded effort is the simulated motors' k_t·U at each step's start."""
    current = rec.motor_torque / plant_k_t(settings)
    return {"peak_abs_A": [float(v) for v in np.max(np.abs(current), axis=0)],
            "steady_A": [float(v) for v in current[-1]],
            "note": "motor current at the start of each step; in policy mode the drive's current varies within "
                    "the step"}


def counts(rec: Flex2Recording, sim: dict, driver: dict) -> dict:
    """What the driver rejected and saturated, the sim's stale answers and re-sent states, repeated states."""
    return {"rejected": int(driver.get("rejected", 0)), "stale": int(sim.get("stale", 0)),
            "retransmits": int(sim.get("retransmits", 0)), "duplicate_states": int(rec.duplicates),
            "saturated": int(driver.get("saturated", 0))}


def whole_run(errors: np.ndarray) -> dict:
    """Peak |e| and RMS of each position error over the whole run: the transient, where a drive's limits show."""
    return {"peak_abs": {ERROR_NAMES[c]: float(np.max(np.abs(errors[:, c]))) for c in POSITION_COLUMNS},
            "rms": {ERROR_NAMES[c]: float(np.sqrt(np.mean(errors[:, c] ** 2))) for c in POSITION_COLUMNS}}


def add_twins(report: dict, settings: dict, drive: dict | None, realtime: dict | None) -> None:
    """The drive's report beside the ideal source's twin, the real-time loop's beside the lockstep twin, from the
    report's window errors and whole-run RMS."""
    ours, window = (lambda: (report["errors"], report["whole_run"]["rms"])), tuple(report["window"])
    if drive is not None:
        report["drive"] = {**drive, "ideal": beside_twin(ours, window, {**settings, "mode": "ideal"})}
    if realtime is not None:
        report["realtime"] = {**realtime, "lockstep": beside_twin(ours, window, settings)}


def analyse(rec: Flex2Recording, window: tuple[float, float] | None = None, published: dict | None = None) -> dict:
    """The report of one run (report.json): errors in the window, currents, counts, the published match."""
    if not len(rec.t):
        raise NotAnalysable(f"{rec.path}: no state with a matching reference was recorded")
    window, window_note = analysis_window(rec.run_info, float(rec.t[0]), float(rec.t[-1]), window)
    errors = windowed_extremes(rec.t, rec.errors, window)
    settings = rec.run_info.get("settings", {})
    report = report_of_run(rec, window, window_note, errors, currents(rec, settings), whole_run(rec.errors),
                           len(rec.t))
    Ts = float(settings.get("Ts", 1e-3))
    add_twins(report, settings,
              drive_analysis.drive_report(rec.drive, Ts, float(settings.get("current_limit", math.inf)))
              if rec.drive is not None else None,
              loop_timing_analysis.timing_report(rec.loop, Ts, rec.diagnostics) if rec.loop is not None else None)
    if published and not window_note:
        report["published"] = compare(errors, published)
    return report


def report_of_run(rec: Flex2Recording, window, window_note: str, errors: dict, motor_currents: dict,
                  whole: dict, samples: int) -> dict:
    """report.json of a run from its statistics (computed whole by `analyse`, or stretch by stretch by
    arm_flex2.streamed) and what `rec` says of the run: its description, statuses, design, duplicates."""
    settings = rec.run_info.get("settings", {})
    sim = last_status_values(rec.diagnostics, "sim")
    return {
        "scenario": rec.run_info.get("scenario", "unknown"),
        "system": "flex2",
        "controller": settings.get("controller", "unknown"),
        "settings": settings,
        # live changes (`ros2 param set`), each from the step it took effect: the window may straddle one
        "parameter_changes": rec.run_info.get("parameter_changes", []),
        "error_definition": ERROR_READING,
        "window": list(window),
        "window_note": window_note,
        "errors": errors,
        "currents": motor_currents,
        "steps": int(sim.get("steps", samples - 1)),
        "wall_s": float(sim.get("wall_s", "nan")),
        "steps_per_s": float(sim.get("steps_per_s", "nan")),
        "counts": counts(rec, sim, last_status_values(rec.diagnostics, "current_driver")),
        "sim_exit_code": int(sim.get("exit_code", -1)) if sim else None,
        "sim_message": next((d["message"] for d in reversed(rec.diagnostics) if d["name"] == "sim"), ""),
        "truncated": rec.truncated,
        "truncation_reason": rec.truncation_reason,
        "design": rec.design,
        "samples": int(samples),
        "whole_run": whole,
    }


@functools.lru_cache(maxsize=4)
def _twin(settings_json: str):
    from arm_common.system import simulate
    return simulate("flex2", json.loads(settings_json))


def twin_run(settings: dict):
    """The numpy twin of a run's settings (it equals the lockstep stack bit for bit), or None (none for these
    settings, it diverged, or the run is longer than LONGEST_TWIN_S)."""
    if float(settings.get("duration", 0.0)) > LONGEST_TWIN_S:
        return None
    try:
        twin = _twin(json.dumps(settings, sort_keys=True, default=float))
    except (KeyError, ValueError):
        return None
    return None if twin.diverged_at is not None else twin


def twin_comparison(rec: "Flex2Recording", settings: dict, window) -> dict | None:
    """This run's window errors and whole-run RMS beside those of the twin of `settings`."""
    return beside_twin(lambda: (windowed_extremes(rec.t, rec.errors, window), whole_run(rec.errors)["rms"]),
                       window, settings)


def beside_twin(ours, window, settings: dict) -> dict | None:
    """A run's window errors and whole-run RMS of its position errors (`ours()`: windowed_extremes' and
    whole_run's, read only when there is a twin that reaches the window) beside the twin's."""
    twin = twin_run(settings)
    if twin is None or twin.t[-1] < window[0]:
        return None
    errors, rms = ours()
    e_twin = ERROR_SIGN * (twin.x - twin.extra["x_ref"])
    theirs = windowed_extremes(twin.t, e_twin, window)
    out = {}
    for name, c in zip(POSITION_ERRORS, POSITION_COLUMNS):
        out[name] = {"run": errors[name]["signed"], "twin": theirs[name]["signed"],
                     "difference": errors[name]["signed"] - theirs[name]["signed"],
                     "rms_run": rms[name], "rms_twin": float(np.sqrt(np.mean(e_twin[:, c] ** 2)))}
    return out


def twin_table(rows: dict, ours: str, theirs: str) -> str:
    """A run beside its numpy twin (flex2_analysis.twin_comparison): window errors and whole-run RMS."""
    out = [f"| error | {ours} | {theirs} | difference | RMS, {ours} | RMS, {theirs} |", "|---|---|---|---|---|---|"]
    for name, r in rows.items():
        out.append(f"| {name} | {r['run']:.6g} | {r['twin']:.6g} | {r['difference']:+.3g} | {r['rms_run']:.4g} "
                   f"| {r['rms_twin']:.4g} |")
    return "\n".join(out)


def compare(errors: dict, published: dict) -> dict:
    """Ours beside the published value: relative difference, sign agreement."""
    out = {}
    for name, ref in published.items():
        ours = errors[name]["signed"]
        rel = (ours - ref) / abs(ref) if ref else math.nan
        out[name] = {"published": ref, "ours": ours, "relative_difference": rel,
                     "same_sign": bool(np.sign(ours) == np.sign(ref))}
    return out
