"""report.json, report.md and the PNG plots of a run, written next to its recording."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from arm_analysis import drive as drive_analysis, loop_timing as loop_timing_analysis

from arm_analysis.flex2 import analysis as flex2_analysis
from arm_analysis.flex2.analysis import ERROR_NAMES, POSITION_ERRORS, Flex2Recording
from arm_analysis.flex2.published import published_for


def error_table(report: dict) -> str:
    rows = ["| error | ours | published | relative difference |", "|---|---|---|---|"]
    pub = report.get("published") or {}
    for name in ERROR_NAMES:
        ours = report["errors"][name]["signed"]
        if name in pub:
            p = pub[name]
            rows.append(f"| {name} | {ours:.6g} | {p['published']:.6g} | {100 * p['relative_difference']:+.2f} % |")
        else:
            rows.append(f"| {name} | {ours:.6g} | – | – |")
    return "\n".join(rows)


def whole_run_line(whole: dict) -> str:
    return ("Over the whole run: peak |e| " + ", ".join(f"{k} {v:.4g}" for k, v in whole["peak_abs"].items())
            + "; RMS " + ", ".join(f"{k} {v:.4g}" for k, v in whole["rms"].items()) + ".")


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
        *([drive_analysis.markdown(report["drive"], s), ""] if "drive" in report else []),
        *([loop_timing_analysis.markdown(report["realtime"], report["realtime"].get("lockstep")), ""]
          if "realtime" in report else []),
        f"Run: {report['steps']} steps, {report['wall_s']:.2f} s wall ({report['steps_per_s']:.0f} steps/s); "
        f"rejected {report['counts']['rejected']}, stale {report['counts']['stale']}, "
        f"retransmits {report['counts']['retransmits']}; sim: {report['sim_message']}"
        + (f"; recording TRUNCATED ({report['truncation_reason']})" if report["truncated"] else ""),
    ]
    return "\n".join(lines) + "\n"


def _save(fig, ax_list, path: Path, data: dict) -> None:
    """Save the figure and keep the data behind every curve (label → (x, y)) for the tests."""
    data[path.name] = {line.get_label(): (line.get_xdata(), line.get_ydata())
                       for ax in ax_list for line in ax.get_lines()}
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def plots(rec: Flex2Recording, report: dict, out_dir: Path) -> dict:
    """The dissertation's figures: (a) position errors, (b) velocity errors, (c) the steady state, plus link
    and motor angles and motor currents. Returns {file name: {curve label: (x, y)}}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    e, t = rec.errors, rec.t
    data: dict = {}
    title = f"{report['scenario']} {report['controller']}"
    specs = [("errors_position.png", "(a) position errors [rad]", [0, 2, 4, 6], None),
             ("errors_velocity.png", "(b) velocity errors [rad/s]", [1, 3, 5, 7], None),
             ("errors_steady.png", "(c) steady state (window) [rad]", [0, 2, 4, 6], tuple(report["window"]))]
    for fname, label, cols, window in specs:
        fig, ax = plt.subplots(figsize=(8, 4.5))
        mask = np.ones_like(t, dtype=bool) if window is None else (t >= window[0]) & (t <= window[1])
        for c in cols:
            ax.plot(t[mask], e[mask, c], label=ERROR_NAMES[c])
        ax.set_xlabel("t [s]")
        ax.set_title(f"{title}: {label}")
        ax.grid(True, alpha=0.3)
        ax.legend()
        _save(fig, [ax], out_dir / fname, data)
        plt.close(fig)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for k, name in enumerate(("theta1", "theta2", "thetaM1", "thetaM2")):
        a1.plot(t, rec.x[:, 2 * k], label=name)
    a1.set_ylabel("angle [rad]")
    a1.set_title(f"{title}: angles and motor currents")
    a1.legend()
    a1.grid(True, alpha=0.3)
    k_t = float(report["settings"].get("k_t", 0.8))
    for m in range(2):
        a2.plot(t, rec.motor_torque[:, m] / k_t, label=f"U{m + 1}")
    a2.set_yscale("symlog", linthresh=10)
    a2.set_ylabel("current [A]")
    a2.set_xlabel("t [s]")
    a2.legend()
    a2.grid(True, alpha=0.3)
    _save(fig, [a1, a2], out_dir / "angles_currents.png", data)
    plt.close(fig)
    if rec.drive is not None:
        ideal = flex2_analysis.twin_run({**report["settings"], "mode": "ideal"})
        errors = {f"{e} this drive": (t, rec.errors[:, c]) for e, c in (("e1", 0), ("e3", 2))}
        if ideal is not None:
            e_ideal = flex2_analysis.ERROR_SIGN * (ideal.x - ideal.extra["x_ref"])
            errors.update({f"{e} ideal": (ideal.t, e_ideal[:, c]) for e, c in (("e1", 0), ("e3", 2))})
        drive_analysis.plot(rec.drive, float(report["settings"].get("Ts", 1e-3)), title, out_dir / "drive.png",
                            lambda f, axes, path: _save(f, axes, path, data), errors)
    return data


def write(rec: Flex2Recording, report: dict, out_dir: Path, with_plots: bool = True) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "report.json").write_text(json.dumps(report, indent=2, default=float))
    (out_dir / "report.md").write_text(markdown(report))
    files = [out_dir / "report.json", out_dir / "report.md"]
    if with_plots:
        files += [out_dir / name for name in plots(rec, report, out_dir)]
    return files


def analyse_recording(path: Path, window=None, plots: bool = True) -> dict:
    """Read the recording, analyse it, write report.json/report.md/plots next to it; return the report."""
    path = Path(path)
    rec = flex2_analysis.load_recording(path)
    info = rec.run_info
    pub = published_for(info.get("scenario", ""), info.get("settings", {})) if info else None
    rep = flex2_analysis.analyse(rec, window, pub)
    write(rec, rep, path if path.is_dir() else path.parent, with_plots=plots)
    return rep


__all__ = ["write", "markdown", "error_table", "plots", "analyse_recording", "POSITION_ERRORS"]
