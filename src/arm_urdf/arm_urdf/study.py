"""`arm sweep panda-elasticity`: what series-elastic joints cost the Panda moving its payload.

Two runs of panda-move, the same settings and the same design rule: `urdf=panda` (rigid transmissions, the
rotors' reflected inertia on the links) and `urdf=panda-elastic` (the harmonic drives' flexsplines as springs
between rotors and links). The summary sets each joint's tracking error (largest and RMS) and each motor's
current (peak and RMS) side by side, with the elastic run's ratio to the rigid one: what the elasticity costs.
"""
from __future__ import annotations

import math
from pathlib import Path

from arm_analysis.study import SweepRun

VARIANTS = {"rigid": "panda", "elastic": "panda-elastic"}


def _num(value, fmt: str = ".3e") -> str:
    return "–" if value is None or not math.isfinite(value) else format(value, fmt)


def _ratio(elastic: float, rigid: float) -> str:
    return _num(elastic / rigid, ".2f") if rigid else "–"


class PandaElasticity:
    def runs(self, sets: dict) -> list[SweepRun]:
        if "urdf" in sets:
            raise ValueError("panda-elasticity sets each run's urdf itself; do not --set urdf")
        return [SweepRun(name, "panda-move", {**sets, "urdf": urdf}) for name, urdf in VARIANTS.items()]

    def summarize(self, reports: dict, failures: dict, out_dir: Path) -> str:
        lines = ["# panda-elasticity: the Panda's move with rigid and with series-elastic joints", ""]
        if set(reports) != set(VARIANTS):
            lines.append(f"Needs both runs; have {', '.join(reports) or 'none'}.")
        else:
            lines += self.table(reports["rigid"], reports["elastic"])
        if failures:
            lines += ["", "## Failed runs", ""] + [f"- {name}: {problem.splitlines()[0] if problem else ''}"
                                                  for name, problem in failures.items()]
        return "\n".join(lines) + "\n"

    @staticmethod
    def table(rigid: dict, elastic: dict) -> list[str]:
        lines = ["| joint | largest error rigid [rad] | elastic | ×  | RMS error rigid | elastic | × |",
                 "|---|---|---|---|---|---|---|"]
        for joint, r in rigid["errors"].items():
            e = elastic["errors"][joint]
            lines.append(f"| {joint} | {_num(r['max_abs'])} | {_num(e['max_abs'])} | "
                         f"{_ratio(e['max_abs'], r['max_abs'])} | {_num(r['rms'])} | {_num(e['rms'])} | "
                         f"{_ratio(e['rms'], r['rms'])} |")
        lines += ["", "| motor | peak current rigid [A] | elastic | × | RMS current rigid [A] | elastic | × |",
                  "|---|---|---|---|---|---|---|"]
        for motor, r in rigid["currents"].items():
            e = elastic["currents"][motor]
            lines.append(f"| {motor} | {_num(r['peak_abs'], '.4g')} | {_num(e['peak_abs'], '.4g')} | "
                         f"{_ratio(e['peak_abs'], r['peak_abs'])} | {_num(r['rms'], '.4g')} | {_num(e['rms'], '.4g')} | "
                         f"{_ratio(e['rms'], r['rms'])} |")
        twists = elastic.get("spring_twist", {})
        if twists:
            lines += ["", "Largest spring twist of the elastic run: "
                      + ", ".join(f"{k} {_num(v)} rad" for k, v in twists.items()) + "."]
        return lines


SWEEP = PandaElasticity()
