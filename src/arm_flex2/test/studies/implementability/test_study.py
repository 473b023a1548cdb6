"""The implementability study as a whole (arm_flex2.studies.implementability.study): its quick version writes its
files, tells its progress, and its plot's data are its rows."""
import json

import pytest

from arm_flex2.studies import task_pool
from arm_flex2.studies.implementability import study as fi


def test_the_cases_are_tables_3_to_7s_arms_and_the_quick_study_two_of_them():
    assert fi.VARIANTS == ("published", "physical")
    assert [(c["reference"], c["m2"], c["L2"]) for c in fi.CASES] == [
        ("point", 1.0, 0.8), ("rotating", 1.0, 0.05), ("rotating", 1.0, 0.10), ("rotating", 0.1, 0.10),
        ("rotating", 0.1, 0.05)]
    assert [c["name"] for c in fi.CASES] == ["point", "rotating m2=1 L2=0.05", "rotating m2=1 L2=0.10",
                                             "rotating m2=0.1 L2=0.10", "rotating m2=0.1 L2=0.05"]
    assert fi.QUICK_CASES == (fi.CASES[0], fi.CASES[2])
    assert fi.HORIZON_S == {"point": 0.5, "rotating": 0.010} and fi.MAX_STEPS == 6000


def test_the_full_plan_and_the_quick_one(monkeypatch):
    from arm_flex2.studies.implementability.dlqr_sweep import DLQR_TS
    monkeypatch.setattr(fi.os, "cpu_count", lambda: 8)
    full = fi.plan()
    assert (full.cases, full.variants, full.Ts_list, full.duration, full.window, full.horizons, full.workers,
            full.quick) == (list(fi.CASES), fi.VARIANTS, DLQR_TS, 20.0, (15.0, 20.0), fi.HORIZON_S, 2, False)
    assert full.cases[0] is not fi.CASES[0] and full.horizons is not fi.HORIZON_S    # copies: a run may not edit them
    monkeypatch.setattr(fi.os, "cpu_count", lambda: None)
    assert fi.plan().workers == 1 and fi.plan(workers=3, Ts_list=[1e-3]).Ts_list == (1e-3,)
    quick = fi.plan(quick=True)
    assert (quick.cases, quick.Ts_list, quick.duration, quick.window, quick.horizons, quick.workers, quick.quick) == (
        list(fi.QUICK_CASES), (1e-3, 5e-3), 2.0, (1.5, 2.0), {"point": 0.1, "rotating": 0.001}, 1, True)
    assert fi.plan(quick=True, workers=2, Ts_list=[2e-3], variants=["physical"]).workers == 2
    chosen = fi.plan(cases=[fi.CASES[3]], quick=True, Ts_list=[2e-3], variants=["physical"])
    assert chosen.cases == [fi.CASES[3]] and chosen.Ts_list == (2e-3,) and chosen.variants == ("physical",)
    assert chosen.keys() == [(0, "physical")] and full.keys()[:3] == [(0, "published"), (0, "physical"),
                                                                      (1, "published")]


def test_a_cases_settings_are_its_scenarios_with_its_arm_and_variant():
    from arm_common.scenarios import load
    settings = fi.case_settings(fi.CASES[4], "physical", duration=3.0)
    assert settings == load("flex2-rotating").with_overrides({"m2": 0.1, "L2": 0.05, "variant": "physical",
                                                              "duration": 3.0}).settings
    assert fi.case_settings(fi.CASES[0], "published")["reference"] == "point"


def test_the_linear_entry_samples_the_reference_and_adds_the_start():
    import numpy as np
    from arm_flex2 import gains
    from arm_flex2.model import Flex2Params
    from arm_flex2.studies.implementability.linear_limit import linear_zoh_limit
    assert fi.t_samples(fi.CASES[0], False) == [0.0]
    assert np.array_equal(fi.t_samples(fi.CASES[1], True), np.linspace(0.0, 20.0, 41))
    assert len(fi.t_samples(fi.CASES[1], False)) == 201
    params = Flex2Params(variant="physical")
    assert np.array_equal(fi.published_gain(params), gains.design(params, "published")["K"])
    entry = fi.linear_entry(fi.CASES[0], "physical", True)
    K = fi.published_gain(params)
    assert entry["at_reference"] == linear_zoh_limit(params, K, "point", [0.0])
    assert entry["at_start"] == linear_zoh_limit(params, K, "point", [], extra_states=[np.zeros(8)])
    assert entry["with_start"] == min(entry["at_reference"], entry["at_start"]) and entry["t_samples"] == 1
    assert entry["wall_s"] > 0 and entry["cpu_s"] > 0


def test_the_measured_bracket_is_around_the_linear_limit_and_its_horizon_capped_in_steps():
    assert fi.measured_bracket(0.5, {"with_start": 1e-4, "at_reference": 5e-4}) == (0.3, 5e-5, 2e-4)
    assert fi.measured_bracket(0.01, {"with_start": 2e-6, "at_reference": 2e-6}) == (0.006, 1e-6, 4e-6)
    assert fi.measured_bracket(0.2, {"with_start": 1e-3, "at_reference": 1e-3}) == (0.2, 5e-4, 2e-3)
    assert fi.measured_bracket(0.5, {"with_start": 0.0, "at_reference": 1e-4}) == (pytest.approx(3e-6), 5e-10, 2e-9)


def test_the_result_holds_every_entry_the_plan_and_the_costs():
    p = fi.plan(cases=[fi.CASES[0]], quick=True, variants=["physical"], Ts_list=[1e-3, 5e-3], workers=1)
    row = {"Ts": 1e-3, "diverged": False, "max_abs_position_error": 0.1, "U_peak": [1.0, 2.0], "U_steady": [1.0, 1.0],
           "e1": 0.1, "e3": 0.0, "e5": 0.0, "e7": 0.0, "cpu_s": 0.25}
    linear = {(0, "physical"): {"cpu_s": 1.0, "at_reference": 2e-4, "with_start": 6e-5}}
    measured = {(0, "physical"): {"limit": 7e-5, "cpu_s": 2.0}}
    dlqr = {(0, "physical", 1e-3): row, (0, "physical", 5e-3): {**row, "Ts": 5e-3}}
    result = fi.assemble(p, linear, measured, dlqr)
    assert result["variants"] == ["physical"] and result["cases"][0]["case"] == fi.CASES[0]
    assert result["cases"][0]["variants"]["physical"] == {"linear": linear[(0, "physical")],
                                                          "measured": measured[(0, "physical")],
                                                          "dlqr": [row, {**row, "Ts": 5e-3}]}
    assert result["cases"][0]["variants"]["physical"]["measured"] is not measured[(0, "physical")]
    meta = result["meta"]
    assert meta == {"quick": True, "Ts_list": [1e-3, 5e-3], "duration": 2.0, "window": [1.5, 2.0],
                    "horizons": {"point": 0.1, "rotating": 0.001}, "max_steps": 6000, "criterion": meta["criterion"],
                    "DLQR_Q": [1e4, 1.0, 1e4, 1.0, 100.0, 0.01, 100.0, 0.01], "DLQR_R": [1.0, 1.0], "workers": 1,
                    "t_samples_rotating": 41, "cpu_linear_s": 1.0, "cpu_measured_s": 2.0, "cpu_dlqr_s": 0.5}
    from arm_flex2.studies.implementability import summary
    assert result["summary"] == summary.summary(result) and meta["criterion"].startswith("unstable = the twin")


def test_the_command_runs_the_study_into_its_folder(tmp_path, monkeypatch, capsys):
    calls = []

    def fake(out_dir, quick=False, workers=None, progress=None):
        calls.append((out_dir, quick, workers))
        progress("working")
        return {"meta": {"wall_s": 12.34}}
    monkeypatch.setattr(fi, "study", fake)
    assert fi.main([str(tmp_path), "--quick", "--workers", "3"]) == 0
    assert calls == [(tmp_path, True, 3)]
    assert capsys.readouterr().out == f"working\nwritten to {tmp_path} in 12.3 s\n"
    fi.main([str(tmp_path)])
    assert calls[-1] == (tmp_path, False, None)


def test_quick_study_writes_its_files_and_plot_data_equals_rows(tmp_path, monkeypatch):
    said = []
    monkeypatch.setattr(task_pool.TaskProgress, "LINE_EVERY_S", 0.0)   # a line per task, not every 5 s
    result = fi.study(tmp_path, quick=True, progress=said.append)
    # A word before the long work, then its progress up to the last of its 2 x 2 x (2 Ts + 2) tasks.
    assert said[0].startswith("implementability: the zoh study of 2 cases x 2 variants, 16 tasks")
    assert said[-1].startswith("implementability: 16/16 tasks done") and "ETA 0 s" in said[-1]
    assert len(said) == 17
    for name in ("implementability.json", "implementability.md", "implementability.png"):
        assert (tmp_path / name).is_file() and (tmp_path / name).stat().st_size > 0
    data = json.loads((tmp_path / "implementability.json").read_text())
    assert data["meta"]["quick"] is True
    assert len(data["cases"]) == len(fi.QUICK_CASES)
    panels = data["plot"]["panels"]
    for entry in data["cases"]:
        name = entry["case"]["name"]
        for variant in data["variants"]:
            v = entry["variants"][variant]
            assert v["linear"]["with_start"] > 0 and v["measured"]["limit"] > 0
            ok = [r for r in v["dlqr"] if not r["diverged"]]
            err = panels[f"max_abs_position_error/{variant}"][name]
            cur = panels[f"peak_current/{variant}"][name]
            assert err["Ts"] == [r["Ts"] for r in ok] == cur["Ts"]
            assert err["y"] == [r["max_abs_position_error"] for r in ok]
            assert cur["y"] == [max(r["U_peak"]) for r in ok]
    md = (tmp_path / "implementability.md").read_text()
    assert "linear at x̃(t)" in md and "dlqr" in md
    assert result["plot"] == data["plot"]
