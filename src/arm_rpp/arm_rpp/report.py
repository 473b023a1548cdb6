"""rpp reports: the step metrics of a recording, the paper's claims beside them, the LQR gains.

Everything is read from the MCAP alone (/joint_states, /arm/reference, /diagnostics, /arm/controller_design):

- y_j(t_k): the position of joint j on /joint_states; r_j: its reference on /arm/reference (paired by stamp).
- u_j(t_k): the torque (joint 1) or force (joints 2, 3) held over [t_k, t_k+1). The sim publishes each state with
  the torque of the step that ended there, so u_j(t_k) is the effort of the state stamped t_k+1; the last state has
  none (NaN, never used).
- Per joint (``joint_step``): overshoot, 10-90 % rise time, 2 % settling time (``arm_analysis.step_metrics``, target
  = the reference), peak and RMS |u| and the largest change of u between samples (the kick of a step), over the
  analysis window (default: the whole run). A time the response does not reach within the run is NaN in the
  metrics and null in report.json.

The paper's claims (section 5, read from its Figures 4-6) are tested with thresholds fixed here, before any run:
"small overshoot" = more than ``NO_OVERSHOOT_PCT`` and at most ``SMALL_OVERSHOOT_PCT``; "no overshoot" = at most
``NO_OVERSHOOT_PCT``; "smoothest torques" = the LQR has both the lowest peak |u| and the lowest largest change of u
of the three controllers on that joint (decided by the sweep, which has all three).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from arm_analysis import report_writer
from arm_analysis.recording import NotAnalysable, Recording, as_recording, last_status_values
from arm_analysis.step_metrics import held_rms, step_metrics
from arm_rpp import lqr as rpp_lqr
from arm_rpp.model import JOINT_NAMES

LABELS = {"pid_parallel": "PID parallel (eq 9)", "pid_interactive": "PID interactive (eq 10)",
          "pid_textbook_parallel": "PID textbook parallel", "pid_textbook_series": "PID textbook series",
          "lqr": "LQR"}
NO_OVERSHOOT_PCT = 0.5
SMALL_OVERSHOOT_PCT = 10.0


@dataclass(frozen=True)
class Claim:
    """A qualitative statement of the source about one controller's overshoot on one joint."""

    controller: str
    joint: str
    text: str
    lo_pct: float   # the claim holds for lo < overshoot ≤ hi (lo = -inf: "at most hi")
    hi_pct: float

    def holds(self, overshoot_pct: float) -> bool:
        return self.lo_pct < overshoot_pct <= self.hi_pct


CLAIMS = (
    Claim("pid_parallel", "joint1", "small overshoot", NO_OVERSHOOT_PCT, SMALL_OVERSHOOT_PCT),
    Claim("pid_parallel", "joint2", "no overshoot", -math.inf, NO_OVERSHOOT_PCT),
    Claim("pid_parallel", "joint3", "small overshoot", NO_OVERSHOOT_PCT, SMALL_OVERSHOOT_PCT),
)


# --- reading ----------------------------------------------------------------------------------------------------

@dataclass
class RppRecording:
    t: np.ndarray          # (n,) s, stamps with both a state and a reference
    y: np.ndarray          # (n, 3) joint positions
    r: np.ndarray          # (n, 3) reference positions
    u: np.ndarray          # (n, 3) torque/force held over [t_k, t_k+1); the last row NaN
    run_info: dict
    design: dict | None
    diagnostics: list
    truncated: bool
    truncation_reason: str
    path: Path = field(default=Path("."))


def from_recording(rec: Recording) -> RppRecording:
    """rpp's reading of a recording: y, r and u at the stamps with both a state and a reference."""
    if not rec.has("/joint_states"):
        raise NotAnalysable(f"{rec.path}: no /joint_states in the recording")
    if not rec.has("/arm/reference"):
        raise NotAnalysable(f"{rec.path}: no /arm/reference in the recording")
    states = rec.joint_states
    y = states.columns("position", JOINT_NAMES, "/joint_states")
    effort = states.columns("effort", JOINT_NAMES, "/joint_states")
    u = np.vstack([effort[1:], np.full((1, len(JOINT_NAMES)), np.nan)])  # the effort of t_k+1 was held from t_k
    r = rec.reference.columns("position", JOINT_NAMES, "/arm/reference")
    common, i_state, i_ref = np.intersect1d(states.stamps_ns, rec.reference.stamps_ns, return_indices=True)
    return RppRecording(common / 1e9, y[i_state], r[i_ref], u[i_state], rec.run_info, rec.design, rec.diagnostics,
                        rec.truncated, rec.truncation_reason, rec.path)


def load_recording(source) -> RppRecording:
    """rpp's reading of the recording at a path, or of a loaded Recording."""
    return from_recording(as_recording(source))


# --- metrics ----------------------------------------------------------------------------------------------------

def joint_step(t: np.ndarray, y: np.ndarray, u: np.ndarray, target: float) -> dict:
    """Step metrics of one joint; u[k] is held over [t_k, t_k+1), so u[-1] (after the last sample) is unused."""
    m = step_metrics(t, y, target=target)
    held = np.asarray(u[:-1], dtype=float)
    return {"target": float(target), "final": float(y[-1]), "overshoot_pct": m.overshoot_pct,
            "rise_s": m.rise_time, "settling_s": m.settling_time, "peak_effort": float(np.max(np.abs(held))),
            "rms_effort": held_rms(t, u),
            "max_effort_change": float(np.max(np.abs(np.diff(held, prepend=0.0))))}


def step_table(t: np.ndarray, y: np.ndarray, r: np.ndarray, u: np.ndarray) -> dict:
    """``joint_step`` of every joint; the target is the reference at the first sample (a step)."""
    return {j: joint_step(t, y[:, k], u[:, k], r[0, k]) for k, j in enumerate(JOINT_NAMES)}


def claim_rows(steps_by_controller: dict[str, dict]) -> list[dict]:
    """The overshoot claims whose controller is in `steps_by_controller` ({controller: step table})."""
    rows = []
    for c in CLAIMS:
        if c.controller in steps_by_controller:
            measured = steps_by_controller[c.controller][c.joint]["overshoot_pct"]
            rows.append({"controller": c.controller, "joint": c.joint, "claim": c.text,
                         "overshoot_pct": measured, "agrees": c.holds(measured)})
    return rows


def smoothness_rows(steps_by_controller: dict[str, dict]) -> list[dict]:
    """"LQR gives the smoothest torques", per joint, when the LQR and at least one other controller ran."""
    others = [c for c in steps_by_controller if c != "lqr"]
    if "lqr" not in steps_by_controller or not others:
        return []
    rows = []
    for j in JOINT_NAMES:
        lqr = steps_by_controller["lqr"][j]
        agrees = all(lqr[key] < steps_by_controller[c][j][key]
                     for c in others for key in ("peak_effort", "max_effort_change"))
        rows.append({"joint": j, "claim": "LQR: smoothest torques", "agrees": agrees,
                     "lqr_peak_effort": lqr["peak_effort"],
                     "others_min_peak_effort": min(steps_by_controller[c][j]["peak_effort"] for c in others)})
    return rows


def lqr_reproduction() -> dict:
    """Per joint: the published k beside control.lqr's with the printed weights and with R = 10⁴ (arm_rpp.lqr)."""
    out = {}
    for j in JOINT_NAMES:
        published = rpp_lqr.PUBLISHED_GAINS[j]
        row = {"published": list(published)}
        for which, weights in (("printed_weights", rpp_lqr.printed_weights(j)),
                               ("reproducing_weights", rpp_lqr.reproducing_weights(j))):
            k = rpp_lqr.gain_set(j, which)
            row[which] = {"R": weights[1], "k": k.tolist(),
                          "max_abs_difference": float(np.max(np.abs(k - np.asarray(published)))),
                          "max_relative_difference": float(np.max(rpp_lqr.relative_gain_error(k, published)))}
        out[j] = row
    return out


def _window(rec: RppRecording, window):
    """The analysis window [s] (default: the scenario's) within the recorded span, and the mask of its samples."""
    if len(rec.t) < 2:
        raise NotAnalysable(f"{rec.path}: fewer than two states with a matching reference were recorded")
    window = tuple(rec.run_info.get("window", (0.0, math.inf))) if window is None else tuple(window)
    window = (max(float(window[0]), float(rec.t[0])), min(float(window[1]), float(rec.t[-1])))
    mask = (rec.t >= window[0] - 1e-9) & (rec.t <= window[1] + 1e-9)
    if mask.sum() < 2:
        raise NotAnalysable(f"fewer than two samples in the window {list(window)} s")
    return window, mask


def gains_of(controller: str, joints: dict) -> dict:
    """The gains of the design record per joint: the LQR's k, or each PID's form, (K, Ti, Td) and (kp, ki, kd)."""
    if controller == "lqr":
        return {j: joints[j]["k"] for j in joints}
    return {j: {key: joints[j][key] for key in ("form", "K", "Ti", "Td", "kp", "ki", "kd")} for j in joints}


def run_summary(rec: RppRecording) -> dict:
    """What the sim and the driver said of the run: its steps and speed, the counts, the sim's end."""
    sim = last_status_values(rec.diagnostics, "sim")
    driver = last_status_values(rec.diagnostics, "current_driver")
    return {
        "steps": int(sim.get("steps", len(rec.t) - 1)),
        "wall_s": float(sim.get("wall_s", "nan")),
        "steps_per_s": float(sim.get("steps_per_s", "nan")),
        "counts": {"rejected": int(driver.get("rejected", 0)), "stale": int(sim.get("stale", 0)),
                   "retransmits": int(sim.get("retransmits", 0))},
        "sim_exit_code": int(sim["exit_code"]) if "exit_code" in sim else None,
        "sim_message": next((d["message"] for d in reversed(rec.diagnostics) if d["name"] == "sim"), ""),
        "truncated": rec.truncated,
        "truncation_reason": rec.truncation_reason,
    }


def analyse(rec: RppRecording, window: tuple[float, float] | None = None) -> dict:
    """The report of one run (module docstring); non-finite numbers stay NaN/inf here (report.json: null)."""
    window, mask = _window(rec, window)
    steps = step_table(rec.t[mask], rec.y[mask], rec.r[mask], rec.u[mask])
    design = rec.design or {}
    controller = design.get("controller", rec.run_info.get("settings", {}).get("controller", "unknown"))
    report = {
        "scenario": rec.run_info.get("scenario", "unknown"),
        "system": "rpp",
        "controller": controller,
        "model": design.get("model"),
        "settings": rec.run_info.get("settings", {}),
        "window": list(window),
        "gains": gains_of(controller, design.get("joints", {})),
        "step": steps,
        "claims": claim_rows({controller: steps}),
        **run_summary(rec),
        "design": design,
        "samples": int(mask.sum()),
    }
    if controller == "lqr":
        report["published_gains"] = {j: list(rpp_lqr.PUBLISHED_GAINS[j]) for j in JOINT_NAMES}
        report["lqr_reproduction"] = lqr_reproduction()
    return report


# --- markdown ---------------------------------------------------------------------------------------------------

def _num(value, fmt: str = ".4g") -> str:
    return "not reached" if value is None or not math.isfinite(value) else format(value, fmt)


def metrics_table(steps_by_label: dict[str, dict], joint: str) -> str:
    rows = ["| controller | overshoot % | rise 10-90 % [s] | settling 2 % [s] | peak abs u | RMS u | "
            "largest change of u |", "|---|---|---|---|---|---|---|"]
    for label, steps in steps_by_label.items():
        m = steps[joint]
        rows.append(f"| {label} | {_num(m['overshoot_pct'], '.2f')} | {_num(m['rise_s'], '.3f')} | "
                    f"{_num(m['settling_s'], '.3f')} | {_num(m['peak_effort'])} | {_num(m['rms_effort'])} | "
                    f"{_num(m['max_effort_change'])} |")
    return "\n".join(rows)


def claims_table(claims: list[dict], smoothness: list[dict] = ()) -> str:
    rows = ["| the paper (section 5, Figures 4-6) | the model, through the stack | verdict |", "|---|---|---|"]
    for c in claims:
        rows.append(f"| {LABELS[c['controller']]}, {c['joint']}: {c['claim']} | overshoot "
                    f"{_num(c['overshoot_pct'], '.2f')} % | {'agrees' if c['agrees'] else '**disagrees**'} |")
    for s in smoothness:
        rows.append(f"| {s['claim']}, {s['joint']} | peak abs u {_num(s['lqr_peak_effort'])} against "
                    f"{_num(s['others_min_peak_effort'])} for the best PID | "
                    f"{'agrees' if s['agrees'] else '**disagrees**'} |")
    return "\n".join(rows)


def disagreements(claims: list[dict], smoothness: list[dict] = ()) -> str:
    """One plain sentence on where the model and the paper disagree."""
    bad = [f"{LABELS[c['controller']]} on {c['joint']} gives {c['overshoot_pct']:.1f} % overshoot where the paper "
           f"shows {c['claim']}" for c in claims if not c["agrees"]]
    bad += [f"the LQR's torques on {s['joint']} are not the smoothest" for s in smoothness if not s["agrees"]]
    if not bad:
        return "The model agrees with every claim tested here."
    return "The model disagrees with the paper: " + "; ".join(bad) + "."


def gains_table(reproduction: dict, used: dict | None = None) -> str:
    head = "| joint | " + ("used | " if used else "") + "published | control.lqr, printed Q, R | " \
           "control.lqr, printed Q, R = 10⁴ (joints 1, 2) |"
    rows = [head, "|---|" + ("---|" if used else "") + "---|---|---|"]
    fmt = lambda k: "[" + ", ".join(f"{v:.4f}" for v in k) + "]"  # noqa: E731  (the source prints 4 decimals)
    for j, row in reproduction.items():
        cells = [j] + ([fmt(used[j])] if used else []) + [fmt(row["published"])]
        for which in ("printed_weights", "reproducing_weights"):
            w = row[which]
            cells.append(f"{fmt(w['k'])} (R = {w['R']:g}; max diff {w['max_abs_difference']:.1e})")
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


WEIGHTS_TEXT = ("With the printed A, B, Q and R, `control.lqr` gives the published k of joint 3 only. The printed Q "
                "with R = 10⁴ = 100² (100 times the printed R = 100) gives joints 1 and 2: A's first column is zero, "
                "so k₁ = −√(Q₁₁/R) exactly, and the published k₁ (−0.0100, −0.0141) fixes R = 10⁴; the other entries "
                "then agree to the four printed decimals (joint 1's last digits with A[3, 2] = 5/3 for the printed "
                "1.667).")


def dominant_real_pole(poles) -> float | None:
    """The slowest pole if it is real and at least 10 times slower than every other, else None."""
    ordered = sorted((abs(re), im) for re, im in poles)
    if not ordered or ordered[0][1] != 0.0 or (len(ordered) > 1 and 10 * ordered[0][0] > ordered[1][0]):
        return None
    return -ordered[0][0]


def unreached_notes(report: dict) -> list[str]:
    """A line per joint whose rise or settling time the run did not reach, with the LQR's dominant pole if any."""
    notes = []
    joints = (report.get("design") or {}).get("joints", {})
    for j in JOINT_NAMES:
        m = report["step"][j]
        if math.isfinite(m["rise_s"]) and math.isfinite(m["settling_s"]):
            continue
        note = f"{j}: not reached within the run."
        pole = dominant_real_pole(joints.get(j, {}).get("closed_loop_poles", []))
        if pole is not None:
            tau = -1.0 / pole
            note += (f" Its closed-loop response is first-order: the pole {pole:.3g} 1/s (τ = {tau:.3g} s) "
                     f"dominates, so a 10-90 % rise takes τ ln 9 ≈ {tau * math.log(9):.3g} s and 2 % settling "
                     f"τ ln 50 ≈ {tau * math.log(50):.3g} s.")
        notes.append(note)
    return notes


def markdown(report: dict) -> str:
    s = report["settings"]
    lines = [f"# {report['scenario']}: {LABELS.get(report['controller'], report['controller'])}", "",
             f"model `{report['model']}`, step {s.get('step')}, Ts = {s.get('Ts')} s, duration {s.get('duration')} s, "
             f"window [{report['window'][0]:g}, {report['window'][1]:g}] s; u = joint torque [N·m] / force [N].", ""]
    for j in JOINT_NAMES:
        lines += [f"## {j}", "", metrics_table({LABELS.get(report["controller"], report["controller"]):
                                                 report["step"]}, j), ""]
    notes = unreached_notes(report)
    if notes:
        lines += notes + [""]
    if report["controller"] == "lqr":
        lines += ["## LQR gains (u = −k x)", "", gains_table(report["lqr_reproduction"], report["gains"]), "",
                  WEIGHTS_TEXT, ""]
    if report["claims"]:
        lines += ["## The paper's claims", "", claims_table(report["claims"]), "", disagreements(report["claims"]), ""]
    lines.append(f"Run: {report['steps']} steps, {report['wall_s']:.2f} s wall ({report['steps_per_s']:.0f} steps/s); "
                 f"rejected {report['counts']['rejected']}, stale {report['counts']['stale']}, retransmits "
                 f"{report['counts']['retransmits']}; sim: {report['sim_message']}"
                 + (f"; recording TRUNCATED ({report['truncation_reason']})" if report["truncated"] else ""))
    return "\n".join(lines) + "\n"


# --- plots ------------------------------------------------------------------------------------------------------

def plot_joints(curves: dict[str, RppRecording], out_dir: Path, prefix: str, title: str) -> dict:
    """One figure per joint (the source's Figures 4-6): position and reference above, u below, every curve.
    Returns {file name: {curve label: (x, y)}}."""
    data: dict = {}
    for k, j in enumerate(JOINT_NAMES):
        fig = report_writer.figure(figsize=(8, 6))
        ax_y, ax_u = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
        for label, rec in curves.items():
            ax_y.plot(rec.t, rec.y[:, k], label=label)
            ax_u.step(rec.t[:-1], rec.u[:-1, k], where="post", label=label)  # held over each step
        first = next(iter(curves.values()))
        ax_y.plot(first.t, first.r[:, k], "k--", lw=0.8, label="reference")
        ax_y.set_ylabel("position [rad]" if j == "joint1" else "position [m]")
        ax_y.set_title(f"{title}: {j}")
        report_writer.legend_beside(ax_y)
        ax_y.grid(True, alpha=0.3)
        report_writer.symlog(ax_u, "y", 1.0)  # PID kicks of 1e4-1e5 beside LQR efforts below 10
        ax_u.set_ylabel("u [N·m]" if j == "joint1" else "u [N]")
        ax_u.set_xlabel("t [s]")
        ax_u.grid(True, alpha=0.3)
        report_writer.save_figure(fig, Path(out_dir) / f"{prefix}_{j}.png", data)
    return data


def report_of(rec, window=None) -> dict:
    """The report of a loaded Recording; nothing is written."""
    return analyse(from_recording(as_recording(rec)), window)


def analyse_recording(path, window=None, plots: bool = True, out=None) -> dict:
    """Read the recording (a path, or a loaded Recording), analyse it, and write report.json, report.md and
    step_joint*.png into `out` (default: the bag directory, the run's own report); return the report."""
    source = as_recording(path)
    rec = from_recording(source)
    report = analyse(rec, window)
    label = LABELS.get(report["controller"], report["controller"])
    report_writer.write(report, markdown(report), out if out is not None else report_writer.default_out(source.path),
                        (lambda folder: plot_joints({label: rec}, folder, "step", report["scenario"])) if plots
                        else None)
    return report
