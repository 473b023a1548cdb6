"""`arm sweep flex1-weights`: the LQR's trade-off on flex1-step, one run per current weight R.

R weighs the current against the state error; the table sets each run's step metrics and currents side by side.
Measured with the default Q: R = 10 draws a third of R = 1's peak current but overshoots (3.7 %) and settles
later (0.72 s against 0.40 s); R = 0.1 triples the peak current for a step no faster.
"""
from __future__ import annotations

import math
from pathlib import Path

from arm_analysis.study import SweepRun

R_VALUES = (0.1, 1.0, 10.0)


def _num(value, fmt: str) -> str:
    return "not reached" if value is None or not math.isfinite(value) else format(value, fmt)


class Flex1Weights:
    def runs(self, sets: dict) -> list[SweepRun]:
        if "R" in sets:
            raise ValueError("flex1-weights sets each run's R itself; do not --set R")
        return [SweepRun(f"R={r:g}", "flex1-step", {**sets, "R": r}) for r in R_VALUES]

    def summarize(self, reports: dict, failures: dict, out_dir: Path) -> str:
        lines = ["# flex1-weights: the LQR's current weight R on flex1-step", "",
                 "| R [1/A²] | overshoot % | rise 10-90 % [s] | settling 2 % [s] | peak current [A] | RMS current [A] |",
                 "|---|---|---|---|---|---|"]
        for name, rep in sorted(reports.items(), key=lambda item: item[1]["design"].get("R", math.inf)):
            m = rep["step"]
            lines.append(f"| {rep['design'].get('R', name)} | {_num(m['overshoot_pct'], '.2f')} | "
                         f"{_num(m['rise_s'], '.3f')} | {_num(m['settling_s'], '.3f')} | "
                         f"{_num(m['peak_current_a'], '.4g')} | {_num(m['rms_current_a'], '.4g')} |")
        if failures:
            lines += ["", "## Failed runs", ""] + [f"- {name}: {problem.splitlines()[0] if problem else ''}"
                                                  for name, problem in failures.items()]
        return "\n".join(lines) + "\n"


SWEEP = Flex1Weights()
