"""`arm sweep rpp-compare`: the source's three controllers on the rpp step, one run each, then one comparison.

The summary sets the runs' step metrics side by side per joint (``arm_rpp.report.metrics_table``), plots every
joint's responses together (compare_joint*.png, from the runs' recordings), tests the paper's claims with the
thresholds of ``arm_rpp.report``, and shows the LQR gains beside the published ones.
"""
from __future__ import annotations

import math
from pathlib import Path

from arm_analysis.study import SweepRun
from arm_rpp.model import JOINT_NAMES
from arm_rpp.report import (LABELS, WEIGHTS_TEXT, claim_rows, claims_table, disagreements, gains_table,
                            load_recording, lqr_reproduction, metrics_table, plot_joints, smoothness_rows,
                            unreached_notes)

COMPARED = ("pid_parallel", "pid_interactive", "lqr")


def _from_json(steps: dict) -> dict:
    """A step table read back from report.json (null → NaN)."""
    return {j: {k: (math.nan if v is None else v) for k, v in m.items()} for j, m in steps.items()}


def _headline(problem: str) -> str:
    """The launcher's "stack: ..." line of a failed run's stderr, else its first line."""
    lines = problem.splitlines() or [""]
    return next((line.strip() for line in lines if line.startswith("stack:")), lines[0])


def plot_runs(names, out_dir: Path) -> list[str]:
    """compare_joint*.png from the runs' recordings in out_dir/<name>; a line for each run not plotted."""
    curves, unplotted = {}, []
    for name in names:
        try:
            curves[LABELS[name]] = load_recording(Path(out_dir) / name)
        except (OSError, ValueError) as err:
            unplotted.append(f"- {name}: not plotted, its recording is unreadable ({err})")
    if curves:
        plot_joints(curves, out_dir, "compare", "rpp step of 10")
    return unplotted


def _metrics_section(reports: dict, steps: dict) -> list[str]:
    """The run's settings, a metrics table per joint, and the joints each run did not settle."""
    s = next(iter(reports.values()), {}).get("settings", {})
    by_label = {LABELS[name]: table for name, table in steps.items()}
    lines = ["# rpp-compare: PID (parallel, interactive) against per-joint LQR", "",
             f"Step of {s.get('step')} on every joint at t = 0, Ts = {s.get('Ts')} s, {s.get('duration')} s. "
             "Each controller runs on its own design model (PIDs: the transfer functions, eqs 20-22; LQR: the "
             "printed state-space models of section 3.2; docs/rpp.md).", ""]
    for j in JOINT_NAMES:
        lines += [f"## {j}", "", metrics_table(by_label, j), "", f"![{j}](compare_{j}.png)", ""]
    for name in steps:
        notes = unreached_notes({**reports[name], "step": steps[name]})
        lines += [f"{LABELS[name]}, " + note for note in notes] + ([""] if notes else [])
    return lines


def _claims_and_gains_section(reports: dict, steps: dict) -> list[str]:
    claims, smooth = claim_rows(steps), smoothness_rows(steps)
    return ["## The paper's claims beside the model", "", claims_table(claims, smooth), "",
            disagreements(claims, smooth), "",
            "The paper attributes joint 2's missing overshoot to gravity; the decoupled model G2 = 2/(2s² + 1) "
            "it gives has no gravity term.", "",
            "## LQR gains: used, published, and the weights that reproduce them", "",
            gains_table(lqr_reproduction(), reports["lqr"]["gains"] if "lqr" in reports else None), "",
            WEIGHTS_TEXT, ""]


class RppCompare:
    """`arm sweep rpp-compare`: the three controllers of the source, one run each, then one comparison."""

    def runs(self, sets: dict) -> list[SweepRun]:
        if "controller" in sets:
            raise ValueError("rpp-compare sets each run's controller itself; do not --set controller")
        return [SweepRun(c, "rpp-step", {**sets, "controller": c}) for c in COMPARED]

    def summarize(self, reports: dict, failures: dict, out_dir: Path) -> str:
        """The comparison's markdown (module docstring); the figures go to out_dir."""
        steps = {name: _from_json(reports[name]["step"]) for name in COMPARED if name in reports}
        unplotted = plot_runs(steps, out_dir)
        lines = _metrics_section(reports, steps) + _claims_and_gains_section(reports, steps)
        problems = [f"- {name}: {_headline(problem)}" for name, problem in failures.items()] + unplotted
        if problems:
            lines += ["## Failed runs", ""] + problems
        return "\n".join(lines)


SWEEP = RppCompare()
