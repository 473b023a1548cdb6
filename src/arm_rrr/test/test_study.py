"""arm_rrr.study: `arm sweep rrr-table4` runs every case of Table 4 and sets the rows beside the published ones."""
import json

import pytest

from arm_rrr.planning.table4_cases import TABLE4_CASES
from arm_rrr.report import situation
from arm_rrr.study import SOURCE_NOTES, SWEEP, consistency_checks


def test_sweep_runs_every_case_with_the_published_matrix_by_default():
    runs = SWEEP.runs({})
    assert [r.overrides["case"] for r in runs] == list(TABLE4_CASES) and len(runs) == 21
    assert [r.name for r in runs[:2]] == ["rrr-1a", "rrr-1b"]
    assert all(r.scenario == "rrr-square" and r.overrides["mass_matrix"] == "published" for r in runs)
    assert SWEEP.runs({"mass_matrix": "textbook", "opt_generations": 5})[0].overrides["opt_generations"] == 5
    with pytest.raises(ValueError, match=r"^the rrr-table4 sweep sets `case` itself \(one run per case of Table 4\)$"):
        SWEEP.runs({"case": "1a"})


def test_sweep_summary_flags_an_optimum_worse_than_a_row_of_its_search_space(tmp_path):
    def fake(case, E):
        return {"case": case, "situation": situation(case), "k": 0.0, "alpha_1a_deg": 0.0, "vertex_alphas_deg": None,
                "E": E, "tau_max": [1.0, 2.0, 3.0], "E_applied": E, "tau_max_applied": [1.0, 2.0, 3.0],
                "published": None, "mass_matrix": "published", "tracking": {"ee_max_m": 1e-3}}
    reports = {"rrr-1a": fake("1a", 51.0), "rrr-1b": fake("1b", 52.0), "rrr-1h": fake("1h", 38.0)}
    text = SWEEP.summarize(reports, {"rrr-2a": "exit 1: boom"}, tmp_path)
    assert "E(1b) = 52.000 ≤ E(1a) = 51.000: VIOLATED" in text and "E(1h) = 38.000 ≤ E(1a) = 51.000: holds" in text
    assert "| 2a | k = 0; α_1A = 0° | FAILED: exit 1: boom" in text
    assert (tmp_path / "table4.json").exists()
    assert consistency_checks({}) == ["- (not enough rows)"]


def fake(case, E, **more):
    return {"case": case, "situation": situation(case), "k": 0.0, "alpha_1a_deg": 0.0, "vertex_alphas_deg": None,
            "E": E, "tau_max": [1.0, 2.0, 3.0], "E_applied": E + 0.5, "tau_max_applied": [1.5, 2.5, 3.5],
            "published": None, "mass_matrix": "published", "tracking": {"ee_max_m": 1.25e-3}, **more}


def test_the_summarys_rows(tmp_path):
    pub = {"E": 51.03, "tau_max": [82.63, 32.31, 8.77], "E_relative_difference": -0.001}
    reports = {"rrr-1a": fake("1a", 50.98, published=pub), "rrr-4": fake("4", 40.0, k=None, alpha_1a_deg=12.3456)}
    text = SWEEP.summarize(reports, {}, tmp_path)
    assert "| 1a | k = 0; α_1A = 0° | 0.0000 | 0.000 | 50.98 | 1.00 | 2.00 | 3.00 | 51.03 / 82.63, 32.31, 8.77 | " \
           "-0.10 % | 51.48 | 1.250 |" in text
    assert "| 4 | α at the 5 vertices optimised | – | 12.346 | 40.00 | 1.00 | 2.00 | 3.00 | held out |  | 40.50 | " \
           "1.250 |" in text
    assert "| 1b | k optimised; α_1A = 0° | FAILED: no report |||||||||| " in text
    assert text.splitlines()[0] == "# rrr: Table 4 through the stack"
    assert "Planned torques with the published mass matrix (plant and controller: textbook)." in text
    assert all(note in text for note in SOURCE_NOTES)


def test_the_summary_names_every_mass_matrix_used_and_keeps_a_failures_first_80_characters(tmp_path):
    reports = {"rrr-1a": fake("1a", 51.0, mass_matrix="textbook"), "rrr-2a": fake("2a", 48.0)}
    text = SWEEP.summarize(reports, {"rrr-1b": "x" * 100}, tmp_path)
    assert "with the published, textbook mass matrix" in text
    assert f"| 1b | k optimised; α_1A = 0° | FAILED: {'x' * 80} |||||||||| " in text
    assert "with the ? mass matrix" in SWEEP.summarize({}, {}, tmp_path)


def test_table4_json_holds_each_rows_figures(tmp_path):
    SWEEP.summarize({"rrr-1a": fake("1a", 51.0), "rrr-1b": fake("1b", 52.0)}, {}, tmp_path)
    table = json.loads((tmp_path / "table4.json").read_text())
    assert list(table) == ["1a", "1b"]
    assert table["1a"] == {"situation": "k = 0; α_1A = 0°", "k": 0.0, "alpha_1a_deg": 0.0, "vertex_alphas_deg": None,
                           "E": 51.0, "tau_max": [1.0, 2.0, 3.0], "E_applied": 51.5, "tau_max_applied": [1.5, 2.5, 3.5],
                           "published": None, "mass_matrix": "published"}


def test_each_optimum_is_checked_against_the_fixed_rows_of_its_search_space():
    """b, d, f against a, c, e; g against a, c, e; h against all of a–g; case 4 against 5a–5c."""
    rows = {c: {"E": 50.0} for c in TABLE4_CASES}
    checks = consistency_checks(rows)
    pairs = [line.split(" = ")[0][4:-1] + ">" + line.split("≤ E(")[1].split(")")[0] for line in checks]
    expected = []
    for p in "12":
        expected += [f"{p}b>{p}a", f"{p}d>{p}c", f"{p}f>{p}e", f"{p}g>{p}a", f"{p}g>{p}c", f"{p}g>{p}e"]
        expected += [f"{p}h>{p}{x}" for x in "abcdefg"]
    expected += ["4>5a", "4>5b", "4>5c"]
    assert pairs == expected and all(line.endswith(": holds") for line in checks)


def test_an_optimum_equal_to_a_fixed_row_within_rounding_holds():
    assert consistency_checks({"1a": {"E": 50.0}, "1b": {"E": 50.0 + 4e-8}}) == \
        ["- E(1b) = 50.000 ≤ E(1a) = 50.000: holds"]
    assert consistency_checks({"1a": {"E": 50.0}, "1b": {"E": 50.0 + 1e-7}})[0].endswith("VIOLATED")
    assert consistency_checks({"1a": {"E": 0.1}, "1b": {"E": 0.1 + 5e-10}})[0].endswith("holds")
    assert consistency_checks({"1a": {"E": 0.1}, "1b": {"E": 0.1 + 2e-9}})[0].endswith("VIOLATED")
