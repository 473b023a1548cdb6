"""flex1's report: the link's step response to the set point, read from the recording alone.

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
from pathlib import Path

import numpy as np

from arm_analysis import loop_timing, report_writer
from arm_analysis.recording import Recording, as_recording
from arm_analysis.step_metrics import held_rms, step_metrics
from arm_common.errors import ArmError, RecordingUnreadable
from arm_flex1.model import JOINT_NAMES, MOTOR_NAMES


@dataclass
class Flex1Run:
    """What the report reads of a recording."""
    t: np.ndarray          # (n,) s
    q: np.ndarray          # (n, 2) link and motor angle [rad]
    current: np.ndarray    # (n,) current held over [t_k, t_k+1) [A]; NaN where none was recorded (the last state)
    setpoint: float
    rec: Recording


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


def analyse(run: Flex1Run, window=None) -> dict:
    """The report of one run (module docstring); non-finite numbers stay NaN (report_writer writes null)."""
    rec = run.rec
    window = (rec.window or (0.0, math.inf)) if window is None else tuple(window)
    window = (max(float(window[0]), float(run.t[0])), min(float(window[1]), float(run.t[-1])))
    mask = (run.t >= window[0] - 1e-9) & (run.t <= window[1] + 1e-9)
    if mask.sum() < 2:
        raise ArmError(f"{rec.path}: fewer than two states in the window {list(window)} s")
    design = rec.design or {}
    sim, driver = rec.status("sim"), rec.status("current_driver")
    report = {
        "scenario": rec.scenario,
        "system": "flex1",
        "controller": design.get("controller", "unknown"),
        "settings": rec.settings,
        "window": list(window),
        "step": step_response(run.t[mask], run.q[mask, 0], run.current[mask], run.setpoint,
                              float(design.get("i_star", math.nan))),
        "peak_twist_rad": float(np.max(np.abs(run.q[mask, 0] - run.q[mask, 1]))),
        "design": design,
        "steps": int(sim.get("steps", len(run.t) - 1)),
        "wall_s": float(sim.get("wall_s", "nan")),
        "steps_per_s": float(sim.get("steps_per_s", "nan")),
        "counts": {"rejected": int(driver.get("rejected", 0)), "saturated": int(driver.get("saturated", 0)),
                   "stale": int(sim.get("stale", 0)), "retransmits": int(sim.get("retransmits", 0))},
        "sim_exit_code": int(sim["exit_code"]) if "exit_code" in sim else None,
        "sim_message": rec.status_message("sim"),
        "truncated": rec.truncated,
        "truncation_reason": rec.truncation_reason,
        "samples": int(mask.sum()),
    }
    if rec.has("/arm/loop_timing"):
        report["realtime"] = realtime_costs(run, window, report["step"]["i_star_a"])
    return report


def realtime_costs(run: Flex1Run, window, i_star: float) -> dict:
    """clock=realtime: the loop's timing, and the step response of the lockstep twin of the same settings beside
    the measured one (what the late and held commands cost)."""
    from arm_common.system import simulate
    rec = run.rec
    timing = loop_timing.timing_report(loop_timing.loop_trace(rec.topic("/arm/loop_timing")),
                                       float(rec.node("sim").get("Ts", rec.settings.get("Ts", 1e-3))), rec.diagnostics)
    twin = simulate("flex1", rec.settings)
    mask = (twin.t >= window[0] - 1e-9) & (twin.t <= window[1] + 1e-9)
    current = np.append(twin.current[:, 0], np.nan)   # the last state's current is never applied
    return {"timing": timing,
            "lockstep_step": step_response(twin.t[mask], twin.x[mask, 0], current[mask], run.setpoint, i_star)}


def _num(value, fmt: str = ".4g") -> str:
    return "not reached" if value is None or not math.isfinite(value) else format(value, fmt)


def markdown(report: dict) -> str:
    s, m, d = report["settings"], report["step"], report["design"]
    lines = [f"# {report['scenario']}: LQR + gravity feedforward on the single flexible joint", "",
             f"set point q1* = {_num(m['setpoint_rad'])} rad, Ts = {s.get('Ts', 0.001)} s, duration "
             f"{s.get('duration')} s, window [{report['window'][0]:g}, {report['window'][1]:g}] s", "",
             "| overshoot % | rise 10-90 % [s] | settling 2 % [s] | final error [rad] | peak current [A] | "
             "RMS current [A] | final current / i* [A] | peak twist q1 − q2 [rad] |",
             "|---|---|---|---|---|---|---|---|",
             f"| {_num(m['overshoot_pct'], '.2f')} | {_num(m['rise_s'], '.3f')} | {_num(m['settling_s'], '.3f')} | "
             f"{_num(m['final_error_rad'], '.3e')} | {_num(m['peak_current_a'])} | {_num(m['rms_current_a'])} | "
             f"{_num(m['final_current_a'])} / {_num(m['i_star_a'])} | {_num(report['peak_twist_rad'])} |", ""]
    if d.get("K"):
        poles = ", ".join(f"{re:.3g}{im:+.3g}j" for re, im in d.get("closed_loop_poles", []))
        lines += [f"K = {[round(k, 4) for k in d['K']]} A per (rad, rad/s, rad, rad/s); Q = diag({d['Q']}), "
                  f"R = {d['R']}; closed-loop poles of the linearisation: {poles}", ""]
    if "realtime" in report:
        lock = report["realtime"]["lockstep_step"]
        lines += [loop_timing.markdown(report["realtime"]["timing"]), "",
                  f"The lockstep twin of the same settings: overshoot {_num(lock['overshoot_pct'], '.2f')} %, "
                  f"rise {_num(lock['rise_s'], '.3f')} s, settling {_num(lock['settling_s'], '.3f')} s, final error "
                  f"{_num(lock['final_error_rad'], '.3e')} rad, peak current {_num(lock['peak_current_a'])} A.", ""]
    lines.append(f"Run: {report['steps']} steps, {report['wall_s']:.2f} s wall ({report['steps_per_s']:.0f} steps/s); "
                 f"rejected {report['counts']['rejected']}, saturated {report['counts']['saturated']}, stale "
                 f"{report['counts']['stale']}, retransmits {report['counts']['retransmits']}; sim: "
                 f"{report['sim_message']}"
                 + (f"; recording TRUNCATED ({report['truncation_reason']})" if report["truncated"] else ""))
    return "\n".join(lines) + "\n"


def plot(run: Flex1Run, out_dir: Path, title: str) -> dict:
    """step.png: the angles beside the set point, and the held current. Returns {file: {curve: (x, y)}}."""
    data: dict = {}
    fig = report_writer.figure(figsize=(8, 6))
    ax_q, ax_i = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    ax_q.plot(run.t, run.q[:, 0], label="link q1")
    ax_q.plot(run.t, run.q[:, 1], lw=0.8, label="motor q2")
    ax_q.axhline(run.setpoint, color="k", ls="--", lw=0.8, label="set point")
    ax_q.set_ylabel("angle [rad]")
    ax_q.set_title(title)
    report_writer.legend_beside(ax_q)
    ax_q.grid(True, alpha=0.3)
    ax_i.step(run.t, run.current, where="post", label="current")
    ax_i.set_ylabel("current [A]")
    ax_i.set_xlabel("t [s]")
    ax_i.grid(True, alpha=0.3)
    report_writer.save_figure(fig, Path(out_dir) / "step.png", data)
    return data


def report_of(rec, window=None) -> dict:
    """The report of a recording (a path or a loaded Recording); nothing is written."""
    return analyse(from_recording(as_recording(rec)), window)


def analyse_recording(path, window=None, plots: bool = True, out=None) -> dict:
    """Read the recording (a path or a loaded Recording), analyse it, and write report.json, report.md and
    step.png into `out` (default: the bag directory); return the report."""
    run = from_recording(as_recording(path))
    report = analyse(run, window)
    report_writer.write(report, markdown(report), out if out is not None else report_writer.default_out(run.rec.path),
                        (lambda folder: plot(run, folder, report["scenario"])) if plots else None)
    return report
