"""flex2's report of a run: report.json, report.md and the dissertation's figures (report_writer writes them)."""
from __future__ import annotations

import math
from pathlib import Path

from arm_analysis import drive as drive_analysis, loop_timing as loop_timing_analysis, report_writer
from arm_analysis.recording import Recording, as_recording
from arm_flex2 import analysis as flex2_analysis
from arm_flex2 import streamed
from arm_flex2.analysis import ERROR_NAMES, POSITION_ERRORS, Flex2Recording
from arm_flex2.parameters import motor_k_t, plant_k_t
from arm_flex2.published_tables import published_for
from arm_sim.twin import no_twin_note


def error_table(report: dict) -> str:
    rows = ["| error | ours | published | relative difference |", "|---|---|---|---|"]
    pub = report.get("published") or {}
    for name in ERROR_NAMES:
        ours = report["errors"][name]["signed"]
        if name in pub and name not in POSITION_ERRORS:   # a velocity: the published value gives its order only
            p = pub[name]
            ratio = ours / p["published"] if p["published"] else math.nan
            rows.append(f"| {name} | {ours:.3g} | {p['published']:.3g} | ×{ratio:.2g} (order of magnitude only) |")
        elif name in pub:
            p = pub[name]
            rows.append(f"| {name} | {ours:.6g} | {p['published']:.6g} | {100 * p['relative_difference']:+.2f} % |")
        else:
            rows.append(f"| {name} | {ours:.6g} | – | – |")
    return "\n".join(rows)


def whole_run_line(whole: dict) -> str:
    return ("Over the whole run: peak |e| " + ", ".join(f"{k} {v:.4g}" for k, v in whole["peak_abs"].items())
            + "; RMS " + ", ".join(f"{k} {v:.4g}" for k, v in whole["rms"].items()) + ".")


def no_twin_line(report: dict) -> str:
    """Why a long run has no twin beside it, as a paragraph, or nothing."""
    note = no_twin_note(float(report["settings"].get("duration", 0.0)))
    return "\n\n" + note if note else ""


def drive_text(report: dict) -> str:
    text = drive_analysis.markdown(report["drive"], report["settings"], motor_k_t(report["settings"]))
    if report["drive"].get("ideal"):
        text += ("\n\nThe arm's errors against the ideal current source (the same settings with mode=ideal; "
                 "window statistic and whole-run RMS):\n\n"
                 + flex2_analysis.twin_table(report["drive"]["ideal"], "this drive", "ideal"))
    return text + no_twin_line(report)


def realtime_text(report: dict) -> str:
    text = loop_timing_analysis.markdown(report["realtime"])
    if report["realtime"].get("lockstep"):
        text += "\n\n" + flex2_analysis.twin_table(report["realtime"]["lockstep"], "real-time",
                                                   "lockstep (same settings)")
    return text + no_twin_line(report)


def markdown(report: dict) -> str:
    s = report["settings"]
    lines = [
        f"# {report['scenario']}: {report['controller']}",
        "",
        f"variant `{s.get('variant')}`, command `{s.get('command')}`, gains `{s.get('gains')}`, "
        f"Ts = {s.get('Ts')} s, duration {s.get('duration')} s, m2 = {s.get('m2')}, L2 = {s.get('L2')}",
        "",
        f"Largest signed error over t ∈ [{report['window'][0]:g}, {report['window'][1]:g}] s, "
        f"e = {report['error_definition']} (the reading the published tables need, docs/flex2-model.md). "
        "Velocity errors (e2, e4, e6, e8) sit at the 1e-6 level of the slowest pole and compare by order of "
        "magnitude only.",
        "",
        error_table(report),
        "",
        f"Motor currents: peak |U| = {report['currents']['peak_abs_A'][0]:.4g} / "
        f"{report['currents']['peak_abs_A'][1]:.4g} A, at the end {report['currents']['steady_A'][0]:.4g} / "
        f"{report['currents']['steady_A'][1]:.4g} A.",
        "",
        *([whole_run_line(report["whole_run"]), ""] if "whole_run" in report else []),
        *([drive_text(report), ""] if "drive" in report else []),
        *([realtime_text(report), ""] if "realtime" in report else []),
        f"Run: {report['steps']} steps, {report['wall_s']:.2f} s wall ({report['steps_per_s']:.0f} steps/s); "
        f"rejected {report['counts']['rejected']}, stale {report['counts']['stale']}, "
        f"retransmits {report['counts']['retransmits']}; sim: {report['sim_message']}"
        + (f"; recording TRUNCATED ({report['truncation_reason']})" if report["truncated"] else ""),
    ]
    return "\n".join(lines) + "\n"


ERROR_FIGURES = (("errors_position.png", "(a) position errors [rad]", (0, 2, 4, 6), False),
                 ("errors_velocity.png", "(b) velocity errors [rad/s]", (1, 3, 5, 7), False),
                 ("errors_steady.png", "(c) steady state (window) [rad]", (0, 2, 4, 6), True))
ANGLES = ("theta1", "theta2", "thetaM1", "thetaM2")   # x[0], x[2], x[4], x[6]


def _error_figure(rec: Flex2Recording, title: str, path: Path, data: dict, columns, window=None) -> None:
    """The errors of `columns` over time, within `window` [s] when given."""
    t, e = rec.t, rec.errors
    fig = report_writer.figure(figsize=(8, 4.5))
    ax = fig.subplots()
    mask = slice(None) if window is None else (t >= window[0]) & (t <= window[1])
    for c in columns:
        ax.plot(t[mask], e[mask, c], label=ERROR_NAMES[c])
    ax.set_xlabel("t [s]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    report_writer.legend_beside(ax)
    report_writer.save_figure(fig, path, data)


def _angles_currents_figure(rec: Flex2Recording, title: str, k_t: float, path: Path, data: dict) -> None:
    """The link and motor angles [rad] above the motor currents U = effort / k_t [A] (symlog)."""
    fig = report_writer.figure(figsize=(8, 6))
    a1, a2 = fig.subplots(2, 1, sharex=True)
    for k, name in enumerate(ANGLES):
        a1.plot(rec.t, rec.x[:, 2 * k], label=name)
    a1.set_ylabel("angle [rad]")
    a1.set_title(f"{title}: angles and motor currents")
    report_writer.legend_beside(a1)
    a1.grid(True, alpha=0.3)
    for m in range(2):
        a2.plot(rec.t, rec.motor_torque[:, m] / k_t, label=f"U{m + 1}")
    report_writer.symlog(a2, "y", 10)
    a2.set_ylabel("current [A]")
    a2.set_xlabel("t [s]")
    report_writer.legend_beside(a2)
    a2.grid(True, alpha=0.3)
    report_writer.save_figure(fig, path, data)


def _drive_figure(rec: Flex2Recording, settings: dict, title: str, path: Path, data: dict) -> None:
    """The drive's own figure, with e1 and e3 of this run beside those of the ideal current source's twin."""
    errors = {f"{e} this drive": (rec.t, rec.errors[:, c]) for e, c in (("e1", 0), ("e3", 2))}
    ideal = flex2_analysis.twin_run({**settings, "mode": "ideal"})
    if ideal is not None:
        e_ideal = flex2_analysis.ERROR_SIGN * (ideal.x - ideal.extra["x_ref"])
        errors.update({f"{e} ideal": (ideal.t, e_ideal[:, c]) for e, c in (("e1", 0), ("e3", 2))})
    drive_analysis.plot(rec.drive, float(settings.get("Ts", 1e-3)), title, path, data, errors)


def draw_plots(rec: Flex2Recording, report: dict, out_dir: Path) -> dict:
    """The dissertation's figures: (a) position errors, (b) velocity errors, (c) the steady state, plus link
    and motor angles and motor currents. Returns {file name: {curve label: (x, y)}}."""
    out_dir = Path(out_dir)
    data: dict = {}
    title = f"{report['scenario']} {report['controller']}"
    for fname, label, columns, in_window in ERROR_FIGURES:
        _error_figure(rec, f"{title}: {label}", out_dir / fname, data, columns,
                      tuple(report["window"]) if in_window else None)
    _angles_currents_figure(rec, title, plant_k_t(report["settings"]), out_dir / "angles_currents.png", data)
    if rec.drive is not None:
        _drive_figure(rec, report["settings"], title, out_dir / "drive.png", data)
    return data


def _analysed(source, window) -> tuple[Flex2Recording, dict]:
    rec = flex2_analysis.from_recording(as_recording(source))
    return rec, flex2_analysis.analyse(rec, window, _published_of(rec.run_info))


def report_of(rec, window=None) -> dict:
    """The report of a loaded Recording; nothing is written."""
    return _analysed(rec, window)[1]


def _published_of(info: dict) -> dict | None:
    return published_for(info.get("scenario", ""), info.get("settings", {})) if info else None


def analyse_recording(path, window=None, plots: bool = True, out=None) -> dict:
    """Read the recording (a path: stretch by stretch, arm_flex2.streamed; or a loaded Recording), analyse it,
    and write report.json, report.md and the figures into `out` (default: the bag directory, the run's own
    report); return the report."""
    if isinstance(path, Recording):
        where = path.path
        rec, report = _analysed(path, window)
    else:
        where = Path(path)
        report, rec = streamed.analyse_long(path, window, _published_of)
    report_writer.write(report, markdown(report), out if out is not None else report_writer.default_out(where),
                        (lambda folder: draw_plots(rec, report, folder)) if plots else None)
    return report


STREAMS = True   # a long recording is given by its path, and read stretch by stretch (arm_flex2.streamed)

__all__ = ["markdown", "error_table", "draw_plots", "analyse_recording", "report_of", "POSITION_ERRORS"]
