"""`arm sweep flex2-thesis` (arm_flex2.studies.thesis): its runs, and the dissertation's tables from their reports."""
import math

import numpy as np
import pytest

from arm_flex2.analysis import Flex2Recording, analyse
from arm_flex2.studies.thesis import reduction_pct, study_tables


def synthetic_recording(offset=0.0):
    t = np.linspace(0, 20, 2001)
    x_ref = np.tile([math.pi / 3, 0, math.pi / 2, 0, math.pi / 3, 0, math.pi / 2, 0], (len(t), 1))
    x = x_ref + np.outer(np.exp(-t), np.arange(1, 9)) * 1e-2
    x[:, 0] += offset
    torque = np.column_stack([np.full(len(t), 800.0), np.full(len(t), 400.0)])
    info = {"scenario": "flex2-point", "settings": {"controller": "pd", "reference": "point", "variant": "published",
                                                   "m2": 1.0, "L2": 0.8, "gains": "published", "k_t": 0.8},
            "window": [15.0, 20.0]}
    return Flex2Recording(t, x, x_ref, torque, info, [], None, False, "", 0)


def test_reduction_and_sweep_tables_follow_the_reports():
    base = analyse(synthetic_recording(offset=0.02))
    better = analyse(synthetic_recording(offset=0.01))
    better["settings"] = {**better["settings"], "controller": "pd_ff"}
    tables = study_tables({"a": base, "b": better})
    cell = tables["published"]["point"]
    assert cell["errors"]["pd"]["e1"] == pytest.approx(base["errors"]["e1"]["signed"])
    assert cell["reduction"]["pd_ff"]["e1"] == pytest.approx(
        reduction_pct(better["errors"]["e1"]["signed"], base["errors"]["e1"]["signed"]))
    assert cell["reduction"]["pd_ff"]["e1"] > 0


def test_the_cases_are_the_point_and_the_four_rotating_arms_of_tables_4_to_7():
    from arm_flex2.studies import thesis
    assert thesis.CASES == ((1.0, 0.05), (1.0, 0.10), (0.1, 0.10), (0.1, 0.05)) and thesis.POINT == ("point", 1.0, 0.8)
    assert thesis.CONTROLLERS == ("pd", "pd_ff", "pid_ff")
    assert thesis.case_name("point", 1.0, 0.8) == "point"
    assert thesis.case_name("rotating", 0.1, 0.05) == "rotating_m2-0.1_L2-0.05"


@pytest.mark.parametrize("value, truth", [(True, True), ("true", True), ("True", True), ("1", True), ("yes", True),
                                         (False, False), ("false", False), ("0", False), ("no", False), (1, True)])
def test_a_yes_or_no_setting(value, truth):
    from arm_flex2.studies.thesis import _truthy
    assert _truthy(value) is truth


def test_every_case_controller_and_variant_runs_and_the_rotating_pd_ff_again_redesigned():
    from arm_flex2.studies.thesis import SWEEP
    runs = SWEEP.runs({"duration": 3.0, "variants": "published,physical", "implementability": "false"})
    assert len(runs) == 2 * (5 * 3 + 4)
    names = [r.name for r in runs]
    assert names[:4] == ["published_point_pd", "published_point_pd_ff", "published_point_pid_ff",
                         "published_rotating_m2-1_L2-0.05_pd"]
    assert names[15:19] == [f"published_rotating_m2-{m2:g}_L2-{L2:g}_pd_ff_redesigned"
                            for m2, L2 in ((1.0, 0.05), (1.0, 0.1), (0.1, 0.1), (0.1, 0.05))]
    by_name = {r.name: r for r in runs}
    assert by_name["physical_point_pid_ff"].scenario == "flex2-point"
    assert by_name["physical_point_pid_ff"].overrides == {"variant": "physical", "feedforward": "physical", "m2": 1.0,
                                                          "L2": 0.8, "controller": "pid_ff", "duration": 3.0,
                                                          "compose": True}
    redesigned = by_name["published_rotating_m2-0.1_L2-0.1_pd_ff_redesigned"]
    assert redesigned.scenario == "flex2-rotating" and redesigned.overrides == {
        "variant": "published", "feedforward": "published", "m2": 0.1, "L2": 0.1, "controller": "pd_ff",
        "gains": "lqr", "duration": 3.0, "compose": True}


def test_the_study_settings_choose_the_variants_the_redesign_and_the_layout():
    from arm_flex2.studies.thesis import SWEEP
    runs = SWEEP.runs({"variants": "physical", "redesign": "false", "layout": "containers"})
    assert len(runs) == 15 and {r.overrides["variant"] for r in runs} == {"physical"}
    assert all("compose" not in r.overrides and r.overrides["layout"] == "containers" for r in runs)
    assert len(SWEEP.runs({"compose": False})) == 38 and SWEEP.runs({"compose": False})[0].overrides["compose"] is False


def test_a_runs_cost_is_its_controllers():
    from arm_analysis.study import SweepRun
    from arm_flex2.studies.thesis import SWEEP
    costs = [SWEEP.cost(SweepRun("x", "flex2-point", {"controller": c})) for c in ("pd", "pd_ff", "pid_ff", "lqr")]
    assert costs == [1.0, 1.15, 1.3, 1.0] and SWEEP.cost(SweepRun("x", "flex2-point", {})) == 1.0


def report_of(variant, case, controller, gains="published", e1=0.02, e5=-0.0186):
    m2, L2 = {"point": (1.0, 0.8), "rotating": (1.0, 0.05)}[case]
    errors = {n: {"signed": v, "max_abs": abs(v)}
              for n, v in zip([f"e{i}" for i in range(1, 9)], (e1, 6e-6, 0.0054, -6e-7, e5, -6e-7, -0.0029, 6e-7))}
    return {"settings": {"variant": variant, "reference": case, "m2": m2, "L2": L2, "controller": controller,
                         "gains": gains}, "errors": errors,
            "currents": {"peak_abs_A": [2e6, 1e6], "steady_A": [-1179.0, 1769.0]}}


def test_the_tables_hold_every_run_by_variant_case_and_controller():
    reports = {"a": report_of("published", "point", "pd"), "b": report_of("published", "point", "pd_ff", e1=0.01),
               "c": report_of("published", "rotating", "pd_ff", gains="lqr"),
               "d": report_of("physical", "rotating", "pid_ff")}
    tables = study_tables(reports)
    assert list(tables) == ["published", "physical"]
    assert list(tables["published"]) == ["point", "rotating_m2-1_L2-0.05"]
    point = tables["published"]["point"]
    assert point["errors"]["pd"] == {n: v["signed"] for n, v in reports["a"]["errors"].items()}
    assert point["currents"]["pd_ff"] == reports["b"]["currents"]
    assert point["reduction"] == {"pd_ff": {n: reduction_pct(reports["b"]["errors"][n]["signed"],
                                                             reports["a"]["errors"][n]["signed"])
                                            for n in reports["a"]["errors"]}}
    assert point["reduction"]["pd_ff"]["e1"] == pytest.approx(50.0)
    assert list(tables["published"]["rotating_m2-1_L2-0.05"]["errors"]) == ["pd_ff_redesigned"]
    assert tables["published"]["rotating_m2-1_L2-0.05"]["reduction"] == {}      # no pd run to compare with


def test_the_reduction_against_pd_is_positive_when_smaller():
    assert reduction_pct(0.01, 0.02) == 50.0 and reduction_pct(-0.03, 0.02) == pytest.approx(-50.0)
    assert math.isnan(reduction_pct(0.01, 0.0))


def test_every_visible_published_entry_is_set_beside_ours_with_its_note():
    from arm_flex2.published_tables import TABLE3
    from arm_flex2.studies.thesis import PID_NOTES, VELOCITY_NOTE, reproduction_rows
    reports = {c: report_of("published", "point", c, e1=TABLE3[c]["e1"] * 1.001) for c in ("pd", "pid_ff")}
    rows = reproduction_rows(reports)
    assert len(rows) == 24 and {r["table"] for r in rows} == {"3"}
    by = {(r["controller"], r["error"]): r for r in rows}
    assert by[("pd", "e1")]["relative_difference"] == pytest.approx(0.001) and by[("pd", "e1")]["within_5pct"]
    assert by[("pd", "e1")]["ours"] == TABLE3["pd"]["e1"] * 1.001 and by[("pd", "e1")]["note"] == ""
    assert by[("pd", "e2")]["note"] == VELOCITY_NOTE and by[("pid_ff", "e4")]["note"] == VELOCITY_NOTE
    assert by[("pid_ff", "e5")]["note"] == PID_NOTES["e5"] and by[("pid_ff", "e7")]["note"] == PID_NOTES["e7"]
    assert by[("pid_ff", "e1")]["note"] == "" and by[("pd", "e5")]["note"] == ""
    assert by[("pd", "e5")]["within_5pct"] is (abs(by[("pd", "e5")]["relative_difference"]) < 0.05)
    missing = by[("pd_ff", "e1")]                      # no pd_ff run
    assert missing["ours"] is None and missing["relative_difference"] is None and missing["within_5pct"] is False
    assert missing["published"] == TABLE3["pd_ff"]["e1"]
    assert not by[("pid_ff", "e3")]["within_5pct"]     # ours 0.0054 against 0.000777


def test_a_difference_cell_is_a_percentage_for_a_position_and_a_ratio_for_a_velocity():
    from arm_flex2.studies.thesis import difference_cell
    assert difference_cell({"error": "e1", "published": 0.02, "ours": 0.0201, "relative_difference": 0.005}) == \
        "+0.50 %"
    assert difference_cell({"error": "e2", "published": 6e-6, "ours": 1.2e-5, "relative_difference": 1.0}) == "×2"
    assert difference_cell({"error": "e1", "published": 0.02, "ours": None, "relative_difference": None}) == "–"
    assert difference_cell({"error": "e8", "published": 0.0, "ours": 1e-6, "relative_difference": 1.0}) == "–"


def test_the_page_holds_the_tables_of_every_variant_and_case_and_the_reproduction():
    from arm_flex2.studies.thesis import reproduction_rows, study_markdown
    reports = {"a": report_of("published", "point", "pd"), "b": report_of("published", "point", "pd_ff", e1=0.01),
               "c": report_of("published", "rotating", "pd_ff", gains="lqr")}
    lines = study_markdown(reports, {"z": "exit 3", "y": "exit 4"}).split("\n")
    assert lines[:3] == ["# flex2: the published study, through the stack", "",
                         "Errors e = x − x̃ (the tables' reading), largest signed value over t ∈ [15, 20] s. 3 runs "
                         "analysed from their recordings; failed: y, z."]
    assert lines[4] == "## Variant `published`"
    point = lines.index("### point: largest error (Tables 3–7 form)")
    assert lines[point + 1:point + 4] == ["| error | pd | pd_ff |", "|---|---|---|", "| e1 | 0.02 | 0.01 |"]
    reduction = lines.index("Percent reduction of |e_i| against pd (Tables 8–12 form)")
    assert lines[reduction + 1:reduction + 4] == ["| error | pd_ff |", "|---|---|", "| e1 | +50.0 % |"]
    assert lines[reduction + 12].startswith("Motor currents (peak |U| / at the end, A): pd: 2e+06/1e+06 peak, "
                                            "-1179/1769 end; pd_ff: ")
    rotating = lines.index("### rotating_m2-1_L2-0.05: largest error (Tables 3–7 form)")
    assert lines[rotating + 1] == "| error | pd_ff_redesigned |" and rotating > point
    sweep = lines.index("### published: pd across the (m2, L2) sweep (Tables 13–15 form)")
    assert lines[sweep + 1:sweep + 4] == ["| error | rotating_m2-1_L2-0.05 |", "|---|---|", "| e1 | – |"]
    repro = lines.index("## Reproduction: every visible published number (Table 3; Tables 4–7 are held out)")
    rows = reproduction_rows(reports)
    met = sum(r["within_5pct"] for r in rows if r["error"] in ("e1", "e3", "e5", "e7"))
    assert lines[repro + 1] == f"{met} of 12 position errors within 5 %."
    assert lines[repro + 3] == ("| controller | error | published | ours | relative difference (velocities: "
                                "ours/published) | note |")
    assert lines[repro + 5] == "| pd | e1 | 0.02022 | 0.02 | -1.09 % |  |"
    assert lines[-1] == ""                               # no physical run: no comparison of the variants
    assert study_markdown({}, {}).split("\n")[2].endswith("0 runs analysed from their recordings; failed: none.")


def test_the_variants_are_compared_on_the_point_case_in_numbers_from_the_runs():
    from arm_flex2.model import Flex2Params, gravity
    from arm_flex2.studies.thesis import comparison_text
    reports = {"a": report_of("published", "point", "pd"), "b": report_of("physical", "point", "pd", e1=0.021),
               "c": report_of("physical", "point", "pd_ff", e1=0.0105), "d": report_of("published", "point", "pid_ff")}
    lines = comparison_text(study_tables(reports)).split("\n")
    assert lines[0] == "## Published vs physical model (point case)"
    assert lines[1].startswith("- **Load.** Steady motor currents with pd: published 1179 / 1769 A, physical "
                               "1179 / 1769 A. ")
    g = gravity(Flex2Params(), math.pi / 3, math.pi / 2)[0] / 450.0
    assert lines[2].startswith(f"- **Errors.** Nearly the same in both: e1 0.02 (published) vs 0.021 rad (physical), "
                               f"e3 0.0054 vs 0.0054. They are not made by the load: e5 − e1 = -0.0386 / -0.0396 rad "
                               f"is the spring's static deflection G1/k_s = {g:.5g} rad.")
    assert lines[3].startswith("- **Feedforward.** It hardly matters here: with the physical G/k_t it changes e1 by "
                               "50 %, ")
    assert lines[4].startswith("- **Integral action.** pid_ff e1 is 0.02 / – rad.")
    assert comparison_text(study_tables({"a": reports["a"]})) == ""


def test_the_summary_writes_the_tables_and_adds_the_implementability_study(tmp_path, monkeypatch):
    from arm_analysis import report_writer
    from arm_flex2.studies import thesis
    from arm_flex2.studies.implementability import study
    reports = {"a": report_of("published", "point", "pd")}
    text = thesis.SWEEP.summarize(reports, {}, tmp_path, {"implementability": "false"})
    assert text == thesis.study_markdown(reports, {})
    assert report_writer.read(tmp_path / "study.json") == report_writer.restore(
        report_writer.strict(thesis.study_tables(reports)))
    said = []

    def fake_study(out_dir, progress=None):
        said.append(progress)
        (out_dir / "implementability.md").write_text("THE ZOH STUDY")
    monkeypatch.setattr(study, "study", fake_study)
    assert thesis.SWEEP.summarize(reports, {}, tmp_path, None, progress=print) == text + "\n\nTHE ZOH STUDY"
    assert said == [print]
