"""The report of a run of an arm from a URDF, read from the recording alone: report.json, report.md and
tracking.png, of the statistics arm_urdf.analysis computes (a long recording stretch by stretch, arm_urdf.streamed).
"""
from __future__ import annotations

import math
from pathlib import Path

from arm_analysis import report_writer
from arm_analysis.recording import Recording, as_recording
from arm_urdf.analysis import UrdfRun, analyse, from_recording
from arm_urdf.streamed import analyse_long


def _num(value, fmt: str = ".4g") -> str:
    return "–" if value is None or not math.isfinite(value) else format(value, fmt)


def markdown(report: dict) -> str:
    s = report["settings"]
    lines = [f"# {report['scenario']}: {report['controller']} on {report['urdf']}", "",
             f"Ts = {s.get('Ts', 0.001)} s, duration {s.get('duration')} s, window [{report['window'][0]:g}, "
             f"{report['window'][1]:g}] s", "",
             "| link | largest error e = q − q̃ | RMS error | final error |", "|---|---|---|---|"]
    for name, e in report["errors"].items():
        lines.append(f"| {name} | {_num(e['signed'], '.4e')} | {_num(e['rms'], '.3e')} | {_num(e['final'], '.3e')} |")
    lines += ["", "| motor | peak current [A] | RMS current [A] | at the limit [s] |", "|---|---|---|---|"]
    for name, c in report["currents"].items():
        lines.append(f"| {name} | {_num(c['peak_abs'])} | {_num(c['rms'])} | {_num(c['at_limit_s'], '.3f')} |")
    if report["spring_twist"]:
        twists = ", ".join(f"{k} {_num(v, '.3e')}" for k, v in report["spring_twist"].items())
        lines += ["", f"Largest spring twist θ − q: {twists} (rad or m)."]
    counts = report["counts"]
    lines += ["", f"Run: {report['steps']} steps, {report['wall_s']:.2f} s wall ({report['steps_per_s']:.0f} "
              f"steps/s); rejected {counts['rejected']}, saturated {counts['saturated']}, stale {counts['stale']}, "
              f"retransmits {counts['retransmits']}; sim: {report['sim_message']}"
              + (f"; recording TRUNCATED ({report['truncation_reason']})" if report["truncated"] else "")]
    return "\n".join(lines) + "\n"


def plot(run: UrdfRun, out_dir: Path, title: str) -> dict:
    """tracking.png: each link's error against its reference, and the motors' held currents."""
    data: dict = {}
    fig = report_writer.figure(figsize=(8, 6))
    ax_e, ax_i = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    for j, name in enumerate(run.joints[:run.links]):
        ax_e.plot(run.t, run.position[:, j] - run.reference[:, j], lw=0.9, label=name)
    ax_e.set_ylabel("e = q − q̃ [rad or m]")
    ax_e.set_title(title)
    ax_e.grid(True, alpha=0.3)
    report_writer.legend_beside(ax_e)
    for k, name in enumerate(run.motors):
        ax_i.step(run.t, run.current[:, k], where="post", lw=0.9, label=name)
    ax_i.set_ylabel("current [A]")
    ax_i.set_xlabel("t [s]")
    ax_i.grid(True, alpha=0.3)
    report_writer.legend_beside(ax_i)
    report_writer.save_figure(fig, Path(out_dir) / "tracking.png", data)
    return data


def report_of(rec, window=None) -> dict:
    """The report of a recording (a path or a loaded Recording); nothing is written."""
    return analyse(from_recording(as_recording(rec)), window)


def analyse_recording(path, window=None, plots: bool = True, out=None) -> dict:
    """Read (a path: stretch by stretch, arm_urdf.streamed; or a loaded Recording), analyse, and write
    report.json, report.md and tracking.png into `out` (default: the bag)."""
    if isinstance(path, Recording):
        run = from_recording(path)
        report = analyse(run, window)
    else:
        report, run = analyse_long(path, window)
    report_writer.write(report, markdown(report), out if out is not None else report_writer.default_out(run.rec.path),
                        (lambda folder: plot(run, folder, report["scenario"])) if plots else None)
    return report


STREAMS = True   # a long recording is given by its path, and read stretch by stretch (arm_urdf.streamed)
