"""`arm sweep flex2-thesis`: the whole published flex2 study, through the stack, in the dissertation's form.

Runs: `point` (m2 = 1, L2 = 0.8) and `rotating` with (m2, L2) ∈ CASES, each with pd, pd_ff, pid_ff, for each
model variant (default: published and physical), plus — to show what keeping the published gains costs —
`pd_ff` with K re-designed (gains=lqr) for every rotating (m2, L2). Every run is its own recording with its
report and figures; this module turns their reports into:
  Tables 3–7 (largest signed error over [15, 20] s per e_i), Tables 8–12 (percent reduction of |e_i| against
  pd), Tables 13–15 (errors across the (m2, L2) sweep per controller), currents of every run, the
  reproduction of every visible published entry, and the published-vs-physical comparison.
Settings (`--set`): variants=published,physical; compose=true|false; redesign=true|false; any scenario
setting (passed to every run); implementability=true|false (the zoh study, `arm_flex2.studies.implementability`; on).
"""
from __future__ import annotations

import math
from pathlib import Path

from arm_analysis import report_writer
from arm_flex2.analysis import ERROR_NAMES, POSITION_ERRORS, compare
from arm_flex2.published_tables import TABLE3
from arm_analysis.study import SweepRun

CONTROLLERS = ("pd", "pd_ff", "pid_ff")
CONTROLLER_COST = {"pd": 1.0, "pd_ff": 1.15, "pid_ff": 1.3}   # Flex2Study.cost
CASES = ((1.0, 0.05), (1.0, 0.10), (0.1, 0.10), (0.1, 0.05))   # sections 3.2–3.5, Tables 4–7
POINT = ("point", 1.0, 0.8)
STUDY_KEYS = ("variants", "redesign", "implementability")
# Why a published entry may not be met (shown beside every miss).
VELOCITY_NOTE = "velocity error at the 1e-6 level of the slowest pole: order of magnitude only"
# Table 3's pid_ff e5 and e7 differ from ours for different reasons (docs/flex2-model.md, "pid_ff's e5").
PID_NOTES = {
    "e5": ("ours is 0.0010-0.0013 rad more negative than published here and in all four rotating cases; "
           "no reading of the integral action or of the window statistic changes it while e1, pd and pd_ff "
           "match, since the links' balance fixes e5 - e1 whatever the controller does: the cause lies "
           "outside the control law and is not identified (docs/flex2-model.md)"),
    "e7": ("the published value violates the links' static balance by one digit, and the rotating tables' "
           "e7 match: likely transcription (docs/flex2-model.md)"),
}


def case_name(reference: str, m2: float, L2: float) -> str:
    return "point" if reference == "point" else f"rotating_m2-{m2:g}_L2-{L2:g}"


def _cases():
    yield POINT
    for m2, L2 in CASES:
        yield ("rotating", m2, L2)


def _truthy(value) -> bool:
    return value is True or str(value).lower() in ("true", "1", "yes")


class Flex2Study:
    def runs(self, sets: dict) -> list[SweepRun]:
        variants = [v for v in str(sets.get("variants", "published,physical")).split(",") if v]
        common = {k: v for k, v in sets.items() if k not in STUDY_KEYS}
        if "layout" not in common:   # composed unless the user chose a layout (compose and layout exclude each other)
            common.setdefault("compose", True)
        runs = []
        for variant in variants:
            feedforward = "published" if variant == "published" else "physical"
            for reference, m2, L2 in _cases():
                scenario = "flex2-point" if reference == "point" else "flex2-rotating"
                for controller in CONTROLLERS:
                    runs.append(SweepRun(f"{variant}_{case_name(reference, m2, L2)}_{controller}", scenario,
                                         {"variant": variant, "feedforward": feedforward, "m2": m2, "L2": L2,
                                          "controller": controller, **common}))
            if _truthy(sets.get("redesign", True)):
                for m2, L2 in CASES:
                    runs.append(SweepRun(f"{variant}_{case_name('rotating', m2, L2)}_pd_ff_redesigned",
                                         "flex2-rotating",
                                         {"variant": variant, "feedforward": feedforward, "m2": m2, "L2": L2,
                                          "controller": "pd_ff", "gains": "lqr", **common}))
        return runs

    def cost(self, run: SweepRun) -> float:
        """A run's stepping time relative to pd's (measured in one study: pd 6.0–7.1 s, pd_ff 7.3–8.2 s, pid_ff
        8.3–9.5 s for 20 s composed; pid_ff refreshes φ at every step)."""
        return CONTROLLER_COST.get(run.overrides.get("controller"), 1.0)

    def summarize(self, reports: dict, failures: dict, out_dir: Path, sets: dict | None = None,
                  progress=None) -> str:
        text = study_markdown(reports, failures)
        (out_dir / "study.json").write_text(report_writer.dumps(study_tables(reports)))
        if _truthy((sets or {}).get("implementability", True)):
            from arm_flex2.studies.implementability.study import study as implementability_study
            implementability_study(out_dir, progress=progress)
            text += "\n\n" + (out_dir / "implementability.md").read_text()
        return text


SWEEP = Flex2Study()


# -- tables --------------------------------------------------------------------------------------------
def _key(report: dict) -> tuple[str, str, str, bool]:
    s = report["settings"]
    return (s["variant"], case_name(s["reference"], s["m2"], s["L2"]), s["controller"], s["gains"] != "published")


def reduction_pct(e: float, e_pd: float) -> float:
    """Percent reduction of |e| against pd (Tables 8–12); positive = smaller than pd."""
    return math.nan if e_pd == 0 else 100.0 * (abs(e_pd) - abs(e)) / abs(e_pd)


def study_tables(reports: dict) -> dict:
    """variant → case → {errors: {controller: {e_i: signed}}, reduction: {...}, currents: {...}}."""
    out: dict = {}
    for report in reports.values():
        variant, case, controller, redesigned = _key(report)
        label = controller + ("_redesigned" if redesigned else "")
        cell = out.setdefault(variant, {}).setdefault(case, {"errors": {}, "currents": {}, "reduction": {}})
        cell["errors"][label] = {n: report["errors"][n]["signed"] for n in ERROR_NAMES}
        cell["currents"][label] = report["currents"]
    for cases in out.values():
        for cell in cases.values():
            pd = cell["errors"].get("pd")
            if pd is None:
                continue
            for label, errs in cell["errors"].items():
                if label != "pd":
                    cell["reduction"][label] = {n: reduction_pct(errs[n], pd[n]) for n in ERROR_NAMES}
    return out


def reproduction_rows(reports: dict) -> list[dict]:
    """Every visible published entry (Table 3) beside ours; misses carry their likely cause."""
    rows = []
    tables = study_tables(reports).get("published", {}).get("point", {}).get("errors", {})
    for controller, published in TABLE3.items():
        ours = tables.get(controller)
        matched = compare({n: {"signed": v} for n, v in ours.items()}, published) if ours else {}
        for name, value in published.items():
            row = matched.get(name, {})
            rel = row.get("relative_difference")
            note = ""
            if name not in POSITION_ERRORS:
                note = VELOCITY_NOTE
            elif controller == "pid_ff" and name in PID_NOTES:
                note = PID_NOTES[name]
            rows.append({"table": "3", "controller": controller, "error": name, "published": value,
                         "ours": row.get("ours"), "relative_difference": rel,
                         "within_5pct": rel is not None and abs(rel) < 0.05, "note": note})
    return rows


def _fmt(v) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.5g}"


def _error_table(cell: dict, labels) -> list[str]:
    lines = ["| error | " + " | ".join(labels) + " |", "|---" * (len(labels) + 1) + "|"]
    for n in ERROR_NAMES:
        lines.append(f"| {n} | " + " | ".join(_fmt(cell["errors"].get(l, {}).get(n)) for l in labels) + " |")
    return lines


def study_markdown(reports: dict, failures: dict) -> str:
    tables = study_tables(reports)
    lines = ["# flex2: the published study, through the stack", "",
             f"Errors e = x − x̃ (the tables' reading), largest signed value over t ∈ [15, 20] s. "
             f"{len(reports)} runs analysed from their recordings; failed: {', '.join(sorted(failures)) or 'none'}."]
    for variant, cases in tables.items():
        lines += ["", f"## Variant `{variant}`"]
        for case in sorted(cases, key=lambda c: (c != "point", c)):
            cell = cases[case]
            labels = [l for l in (*CONTROLLERS, "pd_ff_redesigned") if l in cell["errors"]]
            lines += ["", f"### {case}: largest error (Tables 3–7 form)", *_error_table(cell, labels)]
            if cell["reduction"]:
                red = [l for l in labels if l in cell["reduction"]]
                lines += ["", "Percent reduction of |e_i| against pd (Tables 8–12 form)",
                          "| error | " + " | ".join(red) + " |", "|---" * (len(red) + 1) + "|"]
                for n in ERROR_NAMES:
                    lines.append(f"| {n} | " + " | ".join(f"{cell['reduction'][l][n]:+.1f} %" for l in red) + " |")
            lines += ["", "Motor currents (peak |U| / at the end, A): " + "; ".join(
                f"{l}: {c['peak_abs_A'][0]:.4g}/{c['peak_abs_A'][1]:.4g} peak, "
                f"{c['steady_A'][0]:.4g}/{c['steady_A'][1]:.4g} end" for l, c in cell["currents"].items())]
        rot = [c for c in cases if c != "point"]
        for controller in CONTROLLERS:
            lines += ["", f"### {variant}: {controller} across the (m2, L2) sweep (Tables 13–15 form)",
                      "| error | " + " | ".join(rot) + " |", "|---" * (len(rot) + 1) + "|"]
            for n in POSITION_ERRORS:
                lines.append(f"| {n} | " + " | ".join(_fmt(cases[c]["errors"].get(controller, {}).get(n))
                                                      for c in rot) + " |")
    rows = reproduction_rows(reports)
    met = sum(r["within_5pct"] for r in rows if r["error"] in POSITION_ERRORS)
    lines += ["", "## Reproduction: every visible published number (Table 3; Tables 4–7 are held out)",
              f"{met} of {sum(r['error'] in POSITION_ERRORS for r in rows)} position errors within 5 %.", "",
              "| controller | error | published | ours | relative difference (velocities: ours/published) | note |",
              "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['controller']} | {r['error']} | {r['published']:.6g} | {_fmt(r['ours'])} | "
                     f"{difference_cell(r)} | {r['note']} |")
    lines += ["", comparison_text(tables)]
    return "\n".join(lines)


def difference_cell(row: dict) -> str:
    """A position error's relative difference in percent; a velocity error compares by order only (a ratio)."""
    if row["relative_difference"] is None or not row["published"]:
        return "–"
    if row["error"] in POSITION_ERRORS:
        return f"{100 * row['relative_difference']:+.2f} %"
    return f"×{row['ours'] / row['published']:.2g}"


def comparison_text(tables: dict) -> str:
    """Published vs physical, in numbers taken from the runs."""
    pub, phy = tables.get("published", {}).get("point"), tables.get("physical", {}).get("point")
    if not pub or not phy:
        return ""

    def steady(cell, label):
        c = cell["currents"].get(label)
        return "–" if c is None else f"{abs(c['steady_A'][0]):.4g} / {abs(c['steady_A'][1]):.4g} A"

    def err(cell, label, n):
        return cell["errors"].get(label, {}).get(n, math.nan)

    def deflection(cell, label):       # e5 − e1 = θM1 − θ1 at rest: the spring's static deflection
        return err(cell, label, "e5") - err(cell, label, "e1")

    from arm_flex2.model import Flex2Params, gravity
    p = Flex2Params()
    g_over_ks = gravity(p, math.pi / 3, math.pi / 2)[0] / p.k_s
    ff_change = 100 * abs(err(phy, "pd_ff", "e1") - err(phy, "pd", "e1")) / abs(err(phy, "pd", "e1"))
    return "\n".join([
        "## Published vs physical model (point case)",
        f"- **Load.** Steady motor currents with pd: published {steady(pub, 'pd')}, physical {steady(phy, 'pd')}. "
        "The printed motor row (−k_s x1) makes each motor hold k_s(θM + θ), about 942 N·m on joint 1; the "
        "physical motor holds only the gravity torque, G/k_t.",
        f"- **Errors.** Nearly the same in both: e1 {_fmt(err(pub, 'pd', 'e1'))} (published) vs "
        f"{_fmt(err(phy, 'pd', 'e1'))} rad (physical), e3 {_fmt(err(pub, 'pd', 'e3'))} vs {_fmt(err(phy, 'pd', 'e3'))}. "
        f"They are not made by the load: e5 − e1 = {_fmt(deflection(pub, 'pd'))} / {_fmt(deflection(phy, 'pd'))} rad "
        f"is the spring's static deflection G1/k_s = {g_over_ks:.5g} rad. The reference puts the motor at the "
        "link's angle (x̃5 = x̃1), which no rest state can meet, and the LQR, weighting link and motor alike, "
        "splits the deflection between them: e1 ≈ −e5.",
        f"- **Feedforward.** It hardly matters here: with the physical G/k_t it changes e1 by {ff_change:.2g} %, and "
        "eq 2.50 (units of acceleration) about as little. The steady error comes from the reference, not from "
        "a missing current: K·e is small beside |K|·|e| because e1 ≈ −e5 and K11 ≈ K15. A consistent reference "
        "(x̃5 = x̃1 + G1/k_s, x̃7 = x̃3 + G2/k_s) would remove it.",
        f"- **Integral action.** pid_ff e1 is {_fmt(err(pub, 'pid_ff', 'e1'))} / {_fmt(err(phy, 'pid_ff', 'e1'))} rad. "
        "rank K_i = 2, so only two combinations of the four position errors are driven to zero, not each one.",
    ])
