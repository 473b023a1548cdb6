"""flex1's reading of a recording and its statistics: the link's step response to the set point.

- q1(t_k), q2(t_k): the link and motor positions on /joint_states (the first copy of each stamp).
- i(t_k): the current held over [t_k, t_k+1), from /arm/motor_current (what the sim applied).
- The set point, K, Q, R and i* come from /arm/controller_design.
- Over the window (default: the scenario's, else the whole run): overshoot, 10-90 % rise and 2 % settling time
  of q1 towards the set point (`arm_analysis.step_metrics`), the final error q1(t_end) − q1*, the peak and RMS
  current, and the final current beside i* (the current that holds the set point). A time the response does not
  reach within the window is NaN here and null in report.json.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arm_analysis import loop_timing
from arm_analysis.recording import Recording
from arm_analysis.step_metrics import held_rms, step_metrics
from arm_common.errors import ArmError, RecordingUnreadable
from arm_flex1.model import JOINT_NAMES, MOTOR_NAMES
from arm_sim.twin import LONGEST_TWIN_S


@dataclass
class Flex1Run:
    """What the report reads of a recording."""
    t: np.ndarray          # (n,) s
    q: np.ndarray          # (n, 2) link and motor angle [rad]
    current: np.ndarray    # (n,) current held over [t_k, t_k+1) [A]; NaN where none was recorded (the last state)
    setpoint: float
    rec: Recording | None      # None in the rows a long run's plot keeps of each stretch


def from_recording(rec: Recording) -> Flex1Run:
    if not rec.has("/joint_states"):
        raise RecordingUnreadable(f"{rec.path}: no /joint_states in the recording (did the run start? see its "
                                  "run/logs)")
    states = rec.joint_states
    q = states.columns("position", JOINT_NAMES)
    current = np.full(len(states), np.nan)
    if rec.has("/arm/motor_current"):
        current = rec.topic("/arm/motor_current").at(states.stamps_ns).columns("effort", MOTOR_NAMES)[:, 0]
    design = rec.design or {}
    setpoint = design.get("setpoint", rec.node("flex1_controller").get("setpoint"))
    if setpoint is None:
        raise RecordingUnreadable(f"{rec.path}: no /arm/controller_design and no set point in its metadata")
    return Flex1Run(states.t, q, current, float(setpoint), rec)


def step_response(t: np.ndarray, q1: np.ndarray, current: np.ndarray, setpoint: float, i_star: float) -> dict:
    """The step metrics of the link; current[k] is held over [t_k, t_k+1), so the last sample's is unused.
    A run that starts on its set point has no step: its overshoot, rise and settling are NaN."""
    nan = math.nan
    m = step_metrics(t, q1, target=setpoint) if q1[0] != setpoint else None
    held = current[:-1]
    return {"setpoint_rad": setpoint, "overshoot_pct": m.overshoot_pct if m else nan, "rise_s": m.rise_time if m else nan,
            "settling_s": m.settling_time if m else nan, "final_error_rad": float(q1[-1] - setpoint),
            "peak_current_a": float(np.nanmax(np.abs(held))),
            "rms_current_a": held_rms(t, current),
            "final_current_a": float(held[-1]), "i_star_a": i_star}


def run_window(rec: Recording, t_first: float, t_end: float, window=None) -> tuple[float, float]:
    """The window [s] to analyse (the run's own unless given, else the whole run), within the run's span."""
    window = (rec.window or (0.0, math.inf)) if window is None else tuple(window)
    return max(float(window[0]), t_first), min(float(window[1]), t_end)


def in_window(t: np.ndarray, window) -> np.ndarray:
    return (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)


def analyse(run: Flex1Run, window=None) -> dict:
    """The report of one run (module docstring); non-finite numbers stay NaN (report_writer writes null)."""
    rec = run.rec
    window = run_window(rec, float(run.t[0]), float(run.t[-1]), window)
    mask = in_window(run.t, window)
    if mask.sum() < 2:
        raise ArmError(f"{rec.path}: fewer than two states in the window {list(window)} s")
    i_star = float((rec.design or {}).get("i_star", math.nan))
    step = step_response(run.t[mask], run.q[mask, 0], run.current[mask], run.setpoint, i_star)
    report = report_of_run(rec, window, step, float(np.max(np.abs(run.q[mask, 0] - run.q[mask, 1]))),
                           int(mask.sum()), len(run.t))
    if rec.has("/arm/loop_timing"):
        timing = loop_timing.timing_report(loop_timing.loop_trace(rec.topic("/arm/loop_timing")), loop_ts(rec),
                                           rec.diagnostics)
        report["realtime"] = {"timing": timing, "lockstep_step": lockstep_step(rec.settings, window, run.setpoint,
                                                                                i_star)}
    return report


def report_of_run(rec: Recording, window, step: dict, peak_twist: float, samples: int, states: int) -> dict:
    """report.json of a run from its statistics (computed whole by `analyse`, or stretch by stretch by
    arm_flex1.streamed) and what `rec` says of the run: its description, design and statuses."""
    design = rec.design or {}
    sim, driver = rec.status("sim"), rec.status("current_driver")
    return {
        "scenario": rec.scenario,
        "system": "flex1",
        "controller": design.get("controller", "unknown"),
        "settings": rec.settings,
        "window": list(window),
        "step": step,
        "peak_twist_rad": peak_twist,
        "design": design,
        "steps": int(sim.get("steps", states - 1)),
        "wall_s": float(sim.get("wall_s", "nan")),
        "steps_per_s": float(sim.get("steps_per_s", "nan")),
        "counts": {"rejected": int(driver.get("rejected", 0)), "saturated": int(driver.get("saturated", 0)),
                   "stale": int(sim.get("stale", 0)), "retransmits": int(sim.get("retransmits", 0))},
        "sim_exit_code": int(sim["exit_code"]) if "exit_code" in sim else None,
        "sim_message": rec.status_message("sim"),
        "truncated": rec.truncated,
        "truncation_reason": rec.truncation_reason,
        "samples": samples,
    }


def loop_ts(rec: Recording) -> float:
    return float(rec.node("sim").get("Ts", rec.settings.get("Ts", 1e-3)))


def lockstep_step(settings: dict, window, setpoint: float, i_star: float) -> dict | None:
    """clock=realtime: the step response of the lockstep twin of the same settings, to set beside the measured
    one (what the late and held commands cost); None for a run longer than the longest twin."""
    from arm_common.system import simulate
    if float(settings.get("duration", 0.0)) > LONGEST_TWIN_S:
        return None
    twin = simulate("flex1", settings)
    mask = in_window(twin.t, window)
    current = np.append(twin.current[:, 0], np.nan)   # the last state's current is never applied
    return step_response(twin.t[mask], twin.x[mask, 0], current[mask], setpoint, i_star)
