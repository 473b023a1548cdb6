"""flex1's report of a run: report.json, report.md and step.png (report_writer writes them), from the recording
alone (arm_flex1.analysis reads it; arm_flex1.streamed reads a long one stretch by stretch)."""
from __future__ import annotations

import math
from pathlib import Path

from arm_analysis import loop_timing, report_writer
from arm_analysis.recording import Recording, as_recording
from arm_flex1 import streamed
from arm_flex1.analysis import Flex1Run, analyse, from_recording
from arm_sim.twin import no_twin_note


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
        lines += [loop_timing.markdown(report["realtime"]["timing"]), "", lockstep_line(report), ""]
    lines.append(f"Run: {report['steps']} steps, {report['wall_s']:.2f} s wall ({report['steps_per_s']:.0f} steps/s); "
                 f"rejected {report['counts']['rejected']}, saturated {report['counts']['saturated']}, stale "
                 f"{report['counts']['stale']}, retransmits {report['counts']['retransmits']}; sim: "
                 f"{report['sim_message']}"
                 + (f"; recording TRUNCATED ({report['truncation_reason']})" if report["truncated"] else ""))
    return "\n".join(lines) + "\n"


def lockstep_line(report: dict) -> str:
    lock = report["realtime"]["lockstep_step"]
    if lock is None:
        return no_twin_note(float(report["settings"].get("duration", 0.0)))
    return (f"The lockstep twin of the same settings: overshoot {_num(lock['overshoot_pct'], '.2f')} %, "
            f"rise {_num(lock['rise_s'], '.3f')} s, settling {_num(lock['settling_s'], '.3f')} s, final error "
            f"{_num(lock['final_error_rad'], '.3e')} rad, peak current {_num(lock['peak_current_a'])} A.")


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
    """Read the recording (a path: stretch by stretch, arm_flex1.streamed; or a loaded Recording), analyse it,
    and write report.json, report.md and step.png into `out` (default: the bag directory); return the report."""
    if isinstance(path, Recording):
        run = from_recording(path)
        report = analyse(run, window)
    else:
        report, run = streamed.analyse_long(path, window)
    report_writer.write(report, markdown(report), out if out is not None else report_writer.default_out(run.rec.path),
                        (lambda folder: plot(run, folder, report["scenario"])) if plots else None)
    return report


STREAMS = True   # a long recording is given by its path, and read stretch by stretch (arm_flex1.streamed)
