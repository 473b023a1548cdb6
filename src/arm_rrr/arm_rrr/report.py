"""The report of an rrr run, read from its recording alone: Table 4's metrics, tracking, plots.

Planned torques: the `effort` of /arm/reference at the planned samples t_0 … t_N (N = duration / Ts; the reference
node hands out the planner's samples). Applied torques: k_t × the current the driver held over [t_k, t_k+1) on
/arm/motor_current, at the same samples (the sim runs N + 1 steps for that). Both get the source's metrics
(eq 60): E = mean over samples of √(τᵀτ), ‖τ_i‖∞ = max |τ_i|. Tracking: the end effector p(q(t_k)) of
/joint_states against the square p_d(t_k), and the joints against the reference.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from arm_analysis import report_writer
from arm_analysis.recording import NotAnalysable, Recording, as_recording, last_status_values
from arm_rrr.planning.redundancy_resolution import LOCAL_METHODS
from arm_rrr.planning.square_task import square_path
from arm_rrr.planning.table4_cases import TABLE4_CASES, TABLE4_PUBLISHED
from arm_rrr.planning.torque_metrics import torque_metrics
from arm_rrr.model import forward_kinematics, joint_positions
from arm_rrr.parameters import JOINT_NAMES, MOTOR_NAMES, RRR_MODEL_PARAMETERS, model_from_config

PLANT_MASS_MATRIX = "textbook"   # the sim and the controller model the rigid arm whatever the planner used


def situation(case: str) -> str:
    """Table 4's 'Situação' column for a case (b–h as we read them: docs/rrr.md)."""
    spec = TABLE4_CASES[case]
    if spec.method in LOCAL_METHODS:
        k = "k optimised" if "k" in spec.optimise else f"k = {spec.k:g}"
        alpha = "α_1A optimised" if "alpha_1a" in spec.optimise else f"α_1A = {spec.alpha_1a_deg:g}°"
        return f"{k}; {alpha}"
    if "vertex_alphas" in spec.optimise:
        return "α at the 5 vertices optimised"
    return f"α_1A = {spec.alpha_1a_deg:g}°; 60°, 45°, 22.5°, 18°"


# ------------------------------------------------------------------------------------------ reading ---------------

@dataclass
class RrrRecording:
    t: np.ndarray             # (n,) planned sample times present in the recording [s]
    q_ref: np.ndarray         # (n, 3) reference q, q̇, q̈ and planned τ
    qd_ref: np.ndarray
    qdd_ref: np.ndarray
    tau_planned: np.ndarray
    q: np.ndarray             # (n, 3) measured joints at t (NaN where no state was recorded)
    qd: np.ndarray
    tau_applied: np.ndarray   # (n, 3) k_t × held current (NaN where none was recorded)
    expected_samples: int
    run_info: dict
    diagnostics: list
    truncated: bool
    truncation_reason: str
    path: Path = field(default=Path("."))

    def node(self, name: str) -> dict:
        return self.run_info.get("nodes", {}).get(name, {})


def plant_model(rec: RrrRecording):
    """The simulated arm of the run (its sim parameters; Table 2 when the recording does not say)."""
    sim = rec.node("sim")
    return model_from_config({p.name: sim.get(p.name, p.default) for p in RRR_MODEL_PARAMETERS})


def from_recording(rec: Recording) -> RrrRecording:
    """rrr's reading of a recording: every series at the planned samples t_0 … t_N that the reference has."""
    info = rec.run_info
    ref_params = rec.node("rrr_reference")
    ts_ns = int(round(ref_params.get("Ts", 1e-3) * 1e9))
    n = int(round(ref_params.get("duration", 2.0) * 1e9 / ts_ns))
    reference = rec.reference if rec.has("/arm/reference") else None
    planned = np.arange(n + 1, dtype=np.int64) * ts_ns
    wanted = planned[reference.has(planned)] if reference is not None else planned[:0]
    if not len(wanted):
        raise NotAnalysable(f"{rec.path}: no /arm/reference sample of the planned trajectory was recorded")
    ref = reference.at(wanted)
    q_ref, qd_ref, qdd_ref, tau = (ref.columns(f, JOINT_NAMES, "/arm/reference")
                                   for f in ("position", "velocity", "acceleration", "effort"))
    states = rec.joint_states.at(wanted)
    q, qd = (states.columns(f, JOINT_NAMES, "/joint_states") for f in ("position", "velocity"))
    k_t = float(rec.node("sim").get("k_t", 1.0))
    # Read by name: a command the driver's watchdog flagged carries extra labelled entries.
    current = rec.topic("/arm/motor_current").at(wanted).columns("effort", MOTOR_NAMES, "/arm/motor_current") \
        if rec.has("/arm/motor_current") else np.full((len(wanted), len(MOTOR_NAMES)), np.nan)
    return RrrRecording(wanted / 1e9, q_ref, qd_ref, qdd_ref, tau, q, qd, k_t * current, n + 1, info,
                        rec.diagnostics, rec.truncated, rec.truncation_reason, rec.path)


def load_recording(source) -> RrrRecording:
    """rrr's reading of the recording at a path, or of a loaded Recording."""
    return from_recording(as_recording(source))


# ----------------------------------------------------------------------------------------- analysis ---------------

def _metrics(tau: np.ndarray) -> tuple[float, list]:
    tau = tau[np.all(np.isfinite(tau), axis=1)]
    if not len(tau):
        return math.nan, [math.nan] * 3
    E, tau_max = torque_metrics(tau)
    return float(E), [float(v) for v in tau_max]


def published_row(case: str, settings: dict) -> dict | None:
    """The visible published row of the case, when the run is that case as printed (no k/α/Ts/duration change)."""
    if case not in TABLE4_PUBLISHED:
        return None
    if settings.get("k") is not None or settings.get("alpha_1a_deg") is not None:
        return None
    if settings.get("Ts", 1e-3) != 1e-3 or settings.get("duration", 2.0) != 2.0:
        return None
    E, *tau_max = TABLE4_PUBLISHED[case]
    return {"E": E, "tau_max": tau_max}


def _window(rec: RrrRecording, window):
    """(t0, t1, mask of the planned samples inside [t0, t1]); the default window is every recorded sample."""
    t0, t1 = (float(rec.t[0]), float(rec.t[-1])) if window is None else (float(window[0]), float(window[1]))
    mask = (rec.t >= t0 - 1e-12) & (rec.t <= t1 + 1e-12)
    if not mask.any():
        raise NotAnalysable(f"no planned sample in the window [{t0}, {t1}] s")
    return t0, t1, mask


def tracking(rec: RrrRecording, mask: np.ndarray) -> dict:
    """The end effector's distance [m] from the square (max, rms, final; the reference's own max) and the joints'
    largest distance [rad] from the reference, over the samples in `mask` that have a measured state."""
    model = plant_model(rec)
    p_desired = square_path(rec.t[mask])[0]
    measured = np.all(np.isfinite(rec.q[mask]), axis=1)
    ee_error = np.linalg.norm(forward_kinematics(rec.q[mask], model)[:, :2] - p_desired, axis=1)[measured]
    ref_error = np.linalg.norm(forward_kinematics(rec.q_ref[mask], model)[:, :2] - p_desired, axis=1)
    joint_error = np.abs(rec.q[mask] - rec.q_ref[mask])[measured]
    return {
        "ee_max_m": float(np.max(ee_error)) if len(ee_error) else math.nan,
        "ee_rms_m": float(np.sqrt(np.mean(ee_error ** 2))) if len(ee_error) else math.nan,
        "ee_final_m": float(ee_error[-1]) if len(ee_error) else math.nan,
        "joint_max_rad": float(np.max(joint_error)) if len(joint_error) else math.nan,
        "reference_ee_max_m": float(np.max(ref_error)),
    }


def resolution(case: str, ref: dict) -> dict:
    """The case's row of Table 4 and the inputs the reference node planned with (its parameters)."""
    method = ref.get("method", TABLE4_CASES.get(case, (None,))[0])
    vertex_alphas = None
    if method not in LOCAL_METHODS and "later_alphas" in ref:
        vertex_alphas = [math.degrees(a) for a in [ref["alpha_1a"], *ref["later_alphas"]]]
    return {
        "case": case,
        "situation": situation(case) if case in TABLE4_CASES else "",
        "method": method,
        "optimised": list(TABLE4_CASES[case].optimise) if case in TABLE4_CASES else [],
        "k": ref.get("k") if method in LOCAL_METHODS else None,
        "alpha_1a_deg": math.degrees(ref["alpha_1a"]) if "alpha_1a" in ref else None,
        "vertex_alphas_deg": vertex_alphas,
        "mass_matrix": ref.get("mass_matrix", "textbook"),
        "plant_mass_matrix": PLANT_MASS_MATRIX,
    }


def run_summary(rec: RrrRecording) -> dict:
    """What the sim and the driver said of the run: its steps and speed, the counts, the sim's end."""
    sim = last_status_values(rec.diagnostics, "sim")
    driver = last_status_values(rec.diagnostics, "current_driver")
    return {
        "steps": int(sim.get("steps", 0)),
        "wall_s": float(sim.get("wall_s", "nan")),
        "steps_per_s": float(sim.get("steps_per_s", "nan")),
        "counts": {"rejected": int(driver.get("rejected", 0)), "saturated": int(driver.get("saturated", 0)),
                   "stale": int(sim.get("stale", 0)), "retransmits": int(sim.get("retransmits", 0))},
        "sim_exit_code": int(sim["exit_code"]) if "exit_code" in sim else None,
        "sim_message": next((d["message"] for d in reversed(rec.diagnostics) if d["name"] == "sim"), ""),
        "truncated": rec.truncated,
        "truncation_reason": rec.truncation_reason,
    }


def _published_comparison(case: str, settings: dict, E: float, tau_max: list) -> dict | None:
    """The visible published row with the planned metrics' relative differences from it, or None."""
    pub = published_row(case, settings)
    if pub:
        pub["E_relative_difference"] = (E - pub["E"]) / pub["E"]
        pub["tau_max_relative_difference"] = [(a - b) / b for a, b in zip(tau_max, pub["tau_max"])]
    return pub


def analyse(rec: RrrRecording, window=None) -> dict:
    """The report of one run (module docstring); a window other than the whole run is not compared with the
    published row."""
    t0, t1, mask = _window(rec, window)
    settings = rec.run_info.get("settings", {})
    case = str(settings.get("case", "?"))
    E, tau_max = _metrics(rec.tau_planned[mask])
    E_applied, tau_max_applied = _metrics(rec.tau_applied[mask])
    ctl = rec.node("rrr_controller")
    return {
        "system": "rrr",
        "scenario": rec.run_info.get("scenario", "unknown"),
        **resolution(case, rec.node("rrr_reference")),
        "E": E,
        "tau_max": tau_max,
        "E_applied": E_applied,
        "tau_max_applied": tau_max_applied,
        "published": _published_comparison(case, settings, E, tau_max) if window is None else None,
        "tracking": tracking(rec, mask),
        "controller": {"law": "computed torque + PD", "omega_n": ctl.get("omega_n"), "zeta": ctl.get("zeta"),
                       "k_t": rec.node("sim").get("k_t"), "model": PLANT_MASS_MATRIX},
        "window": [t0, t1],
        "samples": int(mask.sum()),
        "expected_samples": rec.expected_samples,
        **run_summary(rec),
        "settings": settings,
    }


# ----------------------------------------------------------------------------------------- writing ----------------

def _row(label, E, tau_max, extra=""):
    return f"| {label} | {E:.2f} | {tau_max[0]:.2f} | {tau_max[1]:.2f} | {tau_max[2]:.2f} |{extra}"


def _torque_table(report: dict) -> list[str]:
    """Planned and applied E and ‖τ_i‖∞, and the published row with the differences when there is one."""
    pub = report.get("published")
    lines = ["| torques | E [N m] | ‖τ1‖∞ | ‖τ2‖∞ | ‖τ3‖∞ |", "|---|---|---|---|---|",
             _row("planned (reference)", report["E"], report["tau_max"]),
             _row("applied (closed loop)", report["E_applied"], report["tau_max_applied"])]
    if pub:
        lines.append(_row("published (Table 4)", pub["E"], pub["tau_max"]))
        rel = [pub["E_relative_difference"], *pub["tau_max_relative_difference"]]
        lines.append("| planned − published | " + " | ".join(f"{100 * r:+.2f} %" for r in rel) + " |")
        if report["mass_matrix"] != "published":
            lines += ["", "The published values need `--set mass_matrix=published` (appendix F's M11, docs/rrr.md)."]
    return lines


def _tracking_and_run(report: dict) -> list[str]:
    tr = report["tracking"]
    return [
        f"Tracking: end effector max {1e3 * tr['ee_max_m']:.3f} mm (rms {1e3 * tr['ee_rms_m']:.3f} mm, final "
        f"{1e3 * tr['ee_final_m']:.3f} mm) from the square; joints max {tr['joint_max_rad']:.2e} rad from the "
        f"reference (the Euler-planned reference itself is {1e3 * tr['reference_ee_max_m']:.3f} mm off the square).",
        "",
        f"Run: {report['steps']} steps, {report['wall_s']:.2f} s wall ({report['steps_per_s']:.0f} steps/s); "
        f"rejected {report['counts']['rejected']}, stale {report['counts']['stale']}, retransmits "
        f"{report['counts']['retransmits']}; sim: {report['sim_message']}"
        + (f"; recording TRUNCATED ({report['truncation_reason']})" if report["truncated"] else "")
        + ("" if report["samples"] == report["expected_samples"] or report["window"] != [0.0, 2.0]
           else f"; only {report['samples']} of {report['expected_samples']} samples recorded"),
    ]


def markdown(report: dict) -> str:
    """report.md: the case and its inputs, the torque table, the tracking and the run."""
    where = (f"α at the vertices = ({', '.join(f'{a:.2f}' for a in report['vertex_alphas_deg'])})°"
             if report["vertex_alphas_deg"] else f"k = {report['k']:.6g}, α_1A = {report['alpha_1a_deg']:.4f}°")
    lines = [
        f"# {report['scenario']}: case {report['case']} ({report['situation']})",
        "",
        f"{report['method']}, {where}" + (f" (optimised: {', '.join(report['optimised'])})"
                                          if report["optimised"] else ""),
        f"Planned torques with the **{report['mass_matrix']}** mass matrix; the plant and the controller's model "
        f"are {report['plant_mass_matrix']}. Metrics of eq 60 over {report['samples']} samples "
        f"(t ∈ [{report['window'][0]:g}, {report['window'][1]:g}] s).",
        "",
    ]
    return "\n".join(lines + _torque_table(report) + [""] + _tracking_and_run(report)) + "\n"


def _plot_torques(rec: RrrRecording, title: str, path: Path, data: dict) -> None:
    fig = report_writer.figure(figsize=(8, 7.5))
    axes = fig.subplots(3, 1, sharex=True)
    for j, ax in enumerate(axes):
        ax.plot(rec.t, rec.tau_planned[:, j], label="planned")
        ax.plot(rec.t, rec.tau_applied[:, j], "--", label="applied")
        ax.set_ylabel(f"τ{j + 1} [N m]")
        ax.grid(True, alpha=0.3)
    report_writer.legend_beside(axes[0])
    axes[0].set_title(f"{title}: joint torques")
    axes[-1].set_xlabel("t [s]")
    report_writer.save_figure(fig, path, data)


def _plot_arm_on_square(rec: RrrRecording, title: str, path: Path, data: dict) -> None:
    """The end effector's path beside the square, and the arm drawn at nine times."""
    model = plant_model(rec)
    measured = np.all(np.isfinite(rec.q), axis=1)
    fig = report_writer.figure(figsize=(6.5, 6.5))
    ax = fig.subplots()
    square = square_path(np.linspace(0.0, 2.0, 401))[0]
    ax.plot(square[:, 0], square[:, 1], "k--", lw=1, label="square")
    tip = forward_kinematics(rec.q[measured], model)
    ax.plot(tip[:, 0], tip[:, 1], lw=1.5, label="end effector")
    times = np.linspace(rec.t[0], rec.t[-1], 9)
    viridis = report_writer.colormap("viridis")
    for n, t in enumerate(times):
        i = int(np.argmin(np.abs(rec.t - t)))
        if not measured[i]:
            continue
        points = joint_positions(rec.q[i], model)
        ax.plot(points[:, 0], points[:, 1], "o-", color=viridis(n / (len(times) - 1)), lw=2, ms=4,
                label=f"t = {rec.t[i]:.2f} s")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(f"{title}: the arm along the square")
    report_writer.save_figure(fig, path, data)


def _plot_tracking(rec: RrrRecording, title: str, path: Path, data: dict) -> None:
    fig = report_writer.figure(figsize=(8, 5.5))
    a1, a2 = fig.subplots(2, 1, sharex=True)
    err = np.linalg.norm(forward_kinematics(rec.q, plant_model(rec))[:, :2] - square_path(rec.t)[0], axis=1)
    a1.plot(rec.t, 1e3 * err)
    a1.set_ylabel("|p − p_d| [mm]")
    a1.grid(True, alpha=0.3)
    a1.set_title(f"{title}: tracking")
    for j in range(3):
        a2.plot(rec.t, rec.q[:, j] - rec.q_ref[:, j], label=f"θ{j + 1} − θ{j + 1},ref")
    a2.set_ylabel("joint error [rad]")
    a2.set_xlabel("t [s]")
    report_writer.legend_beside(a2)
    a2.grid(True, alpha=0.3)
    report_writer.save_figure(fig, path, data)


def draw_plots(rec: RrrRecording, report: dict, out_dir: Path) -> dict:
    """torques.png (planned and applied), arm_square.png (the arm along the square) and tracking.png (the
    errors) in out_dir. Returns {file name: {curve label: (x, y)}}."""
    out_dir = Path(out_dir)
    data: dict = {}
    title = f"case {report['case']} ({report['situation']}), {report['mass_matrix']} M"
    _plot_torques(rec, title, out_dir / "torques.png", data)
    _plot_arm_on_square(rec, title, out_dir / "arm_square.png", data)
    _plot_tracking(rec, title, out_dir / "tracking.png", data)
    return data


def report_of(rec, window=None) -> dict:
    """The report of a loaded Recording; nothing is written."""
    return analyse(from_recording(as_recording(rec)), window)


def analyse_recording(path, window=None, plots: bool = True, out=None) -> dict:
    """Read the recording (a path, or a loaded Recording), analyse it, and write report.json, report.md and the
    figures into `out` (default: the bag directory, the run's own report); return the report."""
    source = as_recording(path)
    rec = from_recording(source)
    report = analyse(rec, window)
    report_writer.write(report, markdown(report), out if out is not None else report_writer.default_out(source.path),
                        (lambda folder: draw_plots(rec, report, folder)) if plots else None)
    return report
