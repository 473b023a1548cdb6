"""`arm sweep rrr-table4`: every case of Table 4 through the stack, and the table beside the published rows.

Each case runs as `arm run rrr-square --set case=<case>` with the published mass matrix (appendix F's M11) unless
`--set mass_matrix=textbook`. The summary checks our rows against each other (an optimum cannot be worse than a row
of its own search space) and lists where the source is inconsistent or silent.
"""
from __future__ import annotations

from pathlib import Path

from arm_analysis import report_writer
from arm_analysis.study import SweepRun
from arm_rrr.planning.table4_cases import TABLE4_CASES
from arm_rrr.report import situation


class Table4Sweep:
    """`arm sweep rrr-table4`: every case of Table 4 through the stack, with the published mass matrix unless
    `--set mass_matrix=textbook`; the comparison beside the visible published rows."""

    scenario = "rrr-square"

    def runs(self, sets: dict) -> list[SweepRun]:
        if "case" in sets:
            raise ValueError("the rrr-table4 sweep sets `case` itself (one run per case of Table 4)")
        overrides = {"mass_matrix": "published", **sets}
        return [SweepRun(f"rrr-{case}", self.scenario, {"case": case, **overrides}) for case in TABLE4_CASES]

    def summarize(self, reports: dict, failures: dict, out_dir: Path) -> str:
        """The table of every case beside the published rows, the consistency checks and the source's gaps;
        table4.json in out_dir."""
        by_case = {r["case"]: r for r in reports.values()}
        variants = sorted({r["mass_matrix"] for r in by_case.values()})
        lines = [
            "# rrr: Table 4 through the stack",
            "",
            f"Planned torques with the {', '.join(variants) or '?'} mass matrix (plant and controller: textbook). "
            "Ours: the planned torques read from the recordings (the source's metric); applied: the closed loop's. "
            "Published: the rows the spec shows (the others are held out).",
            "",
            "| case | situation | k | α_1A [°] | E | ‖τ1‖∞ | ‖τ2‖∞ | ‖τ3‖∞ | published E / ‖τ‖∞ | ΔE | E applied | "
            "EE max [mm] |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        lines += [table_row(case, by_case.get(case), failures) for case in TABLE4_CASES]
        lines += ["", "## Checks on our rows (each optimum's search space contains the fixed rows it is compared with)"]
        lines += consistency_checks(by_case)
        lines += ["", "## Where the source is inconsistent or silent", "", *SOURCE_NOTES]
        (Path(out_dir) / "table4.json").write_text(report_writer.dumps(
            {case: {k: by_case[case][k] for k in TABLE4_JSON_FIELDS} for case in TABLE4_CASES if case in by_case}))
        return "\n".join(lines)


TABLE4_JSON_FIELDS = ("situation", "k", "alpha_1a_deg", "vertex_alphas_deg", "E", "tau_max", "E_applied",
                      "tau_max_applied", "published", "mass_matrix")


def table_row(case: str, r: dict | None, failures: dict) -> str:
    """The summary's row of a case: its report beside the published row, or why it failed."""
    if r is None:
        return (f"| {case} | {situation(case)} | FAILED: {failures.get(f'rrr-{case}', 'no report')[:80]}"
                " |||||||||| ")
    pub = r.get("published")
    pub_text = f"{pub['E']:.2f} / " + ", ".join(f"{v:.2f}" for v in pub["tau_max"]) if pub else "held out"
    delta = f"{100 * pub['E_relative_difference']:+.2f} %" if pub else ""
    k = f"{r['k']:.4f}" if r["k"] is not None else "–"
    return (f"| {case} | {r['situation']} | {k} | {r['alpha_1a_deg']:.3f} | {r['E']:.2f} | "
            + " | ".join(f"{v:.2f}" for v in r["tau_max"])
            + f" | {pub_text} | {delta} | {r['E_applied']:.2f} | {1e3 * r['tracking']['ee_max_m']:.3f} |")


def consistency_checks(by_case: dict) -> list[str]:
    """E of an optimised row cannot exceed E of a row inside its search space (else the optimiser missed)."""
    pairs = []
    for p in ("1", "2"):
        pairs += [(f"{p}b", f"{p}a"), (f"{p}d", f"{p}c"), (f"{p}f", f"{p}e")]
        pairs += [(f"{p}g", f"{p}{x}") for x in "ace"]
        pairs += [(f"{p}h", f"{p}{x}") for x in "abcdefg"]
    pairs += [("4", f"5{x}") for x in "abc"]
    out = []
    for better, other in pairs:
        if better in by_case and other in by_case:
            a, b = by_case[better]["E"], by_case[other]["E"]
            ok = a <= b + 1e-9 * max(1.0, abs(b))
            out.append(f"- E({better}) = {a:.3f} ≤ E({other}) = {b:.3f}: {'holds' if ok else 'VIOLATED'}")
    return out or ["- (not enough rows)"]


SOURCE_NOTES = [
    "- Rows b–h: their situations are held out. Section 3.1 names four situations for eight letters; we read "
    "b–f as k = 0 / k optimised at α_1A = 0°, 15°, 30° and g, h as α_1A optimised with k = 0 / k optimised "
    "(docs/rrr.md). Figure 10 lists c–f but not b, consistent with 1b = 1a when the optimum k is 0.",
    "- Appendix F's M11 counts the m3 term twice (inside the m2 bracket). The visible rows are reproduced only "
    "with it (`mass_matrix=published`); it is not a rigid-body inertia, so the plant never uses it.",
    "- The printed loop evaluates c and J̇ with joint velocities it never updates; the table needs the current ones.",
    "- Section 4.3 gives 'five orientations at the vertices 1, 2, 3 and 4' for cases 3, 4: vertex 1 counts twice "
    "(α_1A ≠ α_1D), so five values.",
    "- The conclusions say optimising k alone may even worsen the dynamic performance. k = 0 lies inside the "
    "search interval, so an optimised k can only lower E; only ‖τ‖∞ can grow (see the checks above).",
]

SWEEP = Table4Sweep()
