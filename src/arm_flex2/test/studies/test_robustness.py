"""The flex2 robustness study: its draws, its plant-only settings and its statistics, from synthetic reports."""
import json
import math

import numpy as np
import pytest

from arm_flex2.studies.robustness import PERTURBED, SWEEP, draw_plants, motor_current, nominal, study_table
from arm_common import system


def test_draws_are_log_normal_about_the_nominal_values_and_repeat_with_the_seed():
    centre = nominal({})
    plants = draw_plants(4000, seed=5, spread=0.1, centre=centre)
    assert plants[:3] == draw_plants(3, seed=5, spread=0.1, centre=centre)
    assert plants[:3] != draw_plants(3, seed=6, spread=0.1, centre=centre)
    for name in PERTURBED:
        logs = np.log([p[name] / centre[name] for p in plants])
        # median ln = 0 and σ(ln) = 0.1, within a few standard errors of 4000 draws
        assert abs(np.median(logs)) < 0.006 and abs(np.std(logs) - 0.1) < 0.005, name


def test_every_controller_meets_the_same_plants_and_the_controllers_keep_the_nominal_model():
    runs = SWEEP.runs({"samples": 2, "seed": 1, "duration": 0.3})
    assert [r.name for r in runs] == ["nominal_pd", "nominal_pd_ff", "nominal_pid_ff", "s001_pd", "s001_pd_ff",
                                      "s001_pid_ff", "s002_pd", "s002_pd_ff", "s002_pid_ff"]
    plant = {k: v for k, v in runs[3].overrides.items() if k.startswith("plant.")}
    assert set(plant) == {f"plant.{k}" for k in PERTURBED}
    assert all({k: v for k, v in r.overrides.items() if k.startswith("plant.")} == plant for r in runs[3:6])
    settings = {**json.loads(json.dumps(runs[4].overrides)), "reference": "point"}
    nodes = {n.name: n.params for n in system.resolve("flex2", {**_point(), **settings})}
    assert nodes["sim"]["k_s"] == plant["plant.k_s"] and nodes["sim"]["k_t"] == plant["plant.k_t"]
    for node in ("lqr_pid", "feedforward"):
        assert nodes[node]["k_s"] == 450.0 and nodes[node]["k_t"] == 0.8 and nodes[node]["m2"] == 1.0


def _point():
    from arm_common import scenarios
    return scenarios.load("flex2-point").settings


def _report(name, plant, e1, e5, code=0, peak=(100.0, 50.0)):
    errors = {e: {"signed": v, "max_abs": abs(v)} for e, v in zip(("e1", "e3", "e5", "e7"), (e1, 0.005, e5, -0.003))}
    settings = {"k_t": 0.8, **{f"plant.{k}": v for k, v in plant.items()}}
    return {"settings": settings, "errors": errors, "currents": {"peak_abs_A": list(peak), "steady_A": [-20.0, 3.0]},
            "sim_exit_code": code,
            "sweep_run": {"exit_code": code}}


def test_statistics_unstable_fraction_and_the_ranking_find_a_planted_dependence():
    centre = nominal({})
    rng = np.random.default_rng(0)
    reports, failures = {}, {}
    for i in range(1, 21):
        plant = {k: centre[k] * math.exp(0.1 * rng.standard_normal()) for k in PERTURBED}
        e1 = 0.02 * plant["m2"] / centre["m2"]                  # |e1| grows with m2 alone
        reports[f"s{i:03d}_pd"] = _report(f"s{i:03d}_pd", plant, e1, -0.0186)
    reports["s021_pd"] = _report("s021_pd", centre, 0.0, 0.0, code=3)
    failures["s021_pd"] = "exit 3: diverged"
    failures["s022_pd"] = "exit 4: node 'lqr_pid' stopped answering"
    reports["nominal_pd"] = _report("nominal_pd", centre, 0.02, -0.0186)
    cell = study_table(reports, failures, ("pd",), centre)["pd"]
    assert cell["unstable"] == {"diverged": 1, "of": 21, "fraction": 1 / 21}
    assert [f["run"] for f in cell["failed"]] == ["s022_pd"]
    assert cell["stats"]["e1"]["n"] == 20 and cell["stats"]["e1"]["p50"] == pytest.approx(0.02, rel=0.1)
    assert cell["sensitivity"]["ranking"][0] == "m2" and cell["sensitivity"]["rho"]["m2"]["e1"] == pytest.approx(1.0)
    assert math.isnan(cell["sensitivity"]["rho"]["m2"]["e5"])   # |e5| constant: no correlation to speak of
    assert cell["nominal"]["errors"]["e1"] == 0.02


def test_the_currents_are_the_larger_motors():
    # The report's currents are the simulated motors' own (the plant's k_t: arm_flex2.analysis).
    settings = {"k_t": 0.8, "plant.k_t": 0.5}
    report = {"settings": settings, "currents": {"peak_abs_A": [10.0, 20.0], "steady_A": [-15.0, 5.0]}}
    assert motor_current(report) == 20.0 and motor_current(report, "steady_A") == 15.0


def test_summary_is_markdown_and_strict_json(tmp_path):
    centre = nominal({})
    reports = {f"s00{i}_pd": _report("", {**centre, "m2": 1.0 + 0.1 * i}, 0.02 + 0.001 * i, -0.0186) for i in (1, 2)}
    text = SWEEP.summarize(reports, {}, tmp_path, sets={"controllers": "pd"})
    assert "## pd" in text and "| e1 |" in text and "Unstable (diverged, exit 3): 0 of 2" in text
    data = json.loads((tmp_path / "robustness.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    assert data["pd"]["sensitivity"]["rho"]["k_s"]["e1"] is None   # too few runs: null, not NaN
    assert (tmp_path / "robustness.png").stat().st_size > 0


def test_the_perturbed_parameters_and_the_studys_defaults():
    from arm_flex2.studies import robustness as r
    assert r.PERTURBED == ("k_s", "J", "m1", "m2", "L1", "L2", "k_t")
    assert (r.DEFAULT_SAMPLES, r.DEFAULT_SEED, r.DEFAULT_SPREAD) == (12, 0, 0.1)
    assert r.PERCENTILES == (5, 25, 50, 75, 95) and r.SENSITIVITY_ERRORS == ("e1", "e5")
    assert r.STUDY_KEYS == ("samples", "seed", "spread", "controllers") and SWEEP.options == ("samples", "seed")
    assert nominal({}) == {"k_s": 450.0, "J": 0.0002, "m1": 1.0, "m2": 1.0, "L1": 0.8, "L2": 0.8, "k_t": 0.8}
    assert nominal({"k_s": "480", "Ts": 1.0})["k_s"] == 480.0


def test_drawn_values_keep_six_significant_digits():
    plants = draw_plants(50, seed=2, spread=0.3, centre=nominal({}))
    assert all(float(f"{v:.6g}") == v for p in plants for v in p.values())
    assert len({p["k_s"] for p in plants}) == 50 and draw_plants(3, 2, 0.0, nominal({}))[0] == nominal({})


def test_the_study_refuses_what_it_cannot_run():
    with pytest.raises(ValueError, match=r"^samples=0, spread=0\.1: need samples ≥ 1 and spread ≥ 0$"):
        SWEEP.runs({"samples": 0})
    with pytest.raises(ValueError, match=r"^samples=2, spread=-0\.1: need"):
        SWEEP.runs({"samples": 2, "spread": -0.1})
    with pytest.raises(ValueError, match=r"^controllers='pd,lqr': a comma list of pd, pd_ff, pid_ff$"):
        SWEEP.runs({"controllers": "pd,lqr"})
    with pytest.raises(ValueError, match=r"^controllers=',': a comma list"):
        SWEEP.runs({"controllers": ","})


def test_the_controllers_asked_for_run_each_sample_and_the_study_keys_stay_out_of_the_runs():
    runs = SWEEP.runs({"samples": 1, "controllers": "pid_ff", "seed": 4, "spread": 0.2, "compose": False})
    assert [r.name for r in runs] == ["nominal_pid_ff", "s001_pid_ff"]
    assert runs[0].overrides == {"compose": False, "controller": "pid_ff"}
    assert not {"samples", "seed", "spread", "controllers"} & set(runs[1].overrides)
    drawn = draw_plants(1, 4, 0.2, nominal({}))[0]
    assert {k[len("plant."):]: v for k, v in runs[1].overrides.items() if k.startswith("plant.")} == drawn
    assert SWEEP.runs({})[0].overrides == {"compose": True, "controller": "pd"} and len(SWEEP.runs({})) == 39


def test_a_runs_exit_code_comes_from_its_report_or_its_failure():
    from arm_flex2.studies.robustness import _exit_code, _parse, run_name
    assert _exit_code("a", {"sweep_run": {"exit_code": 3}}, {}) == 3
    assert _exit_code("a", {"sweep_run": {}}, {"a": "exit -9: killed"}) == -9
    assert _exit_code("a", {}, {"a": "no exit code"}) == 0 and _exit_code("a", None, {"a": "gone"}) is None
    assert _exit_code("a", None, {}) is None
    assert run_name(None, "pd") == "nominal_pd" and run_name(7, "pid_ff") == "s007_pid_ff"
    assert _parse("s012_pd_ff") == (12, "pd_ff") and _parse("nominal_pid_ff") == (None, "pid_ff")


def test_percentiles_of_the_stable_runs():
    from arm_flex2.studies.robustness import percentiles
    assert percentiles([]) == {"n": 0}
    out = percentiles(list(range(1, 101)))
    assert out == {"n": 100, "min": 1.0, "max": 100.0, "p5": pytest.approx(5.95), "p25": 25.75, "p50": 50.5,
                   "p75": 75.25, "p95": pytest.approx(95.05)}


def test_the_sensitivity_ranks_what_moves_the_errors_and_leaves_out_what_it_cannot_tell():
    from arm_flex2.studies.robustness import sensitivity
    centre = nominal({})
    rows = [{"plant": {**centre, "m2": 1 + i, "k_s": 450 - 10 * i, "J": 2e-4 + 1e-5 * (i % 2)},
             "errors": {"e1": 0.01 * (1 + i), "e5": -0.02 + 0.001 * (i % 3)}} for i in range(6)]
    out = sensitivity(rows)
    assert out["rho"]["m2"]["e1"] == pytest.approx(1.0) and out["rho"]["k_s"]["e1"] == pytest.approx(-1.0)
    assert math.isnan(out["rho"]["L1"]["e1"])                 # a parameter that was not varied
    assert out["ranking"][0] in ("m2", "k_s") and "L1" not in out["ranking"] and "J" in out["ranking"]
    assert out["mean_abs_rho"]["m2"] == pytest.approx((1.0 + abs(out["rho"]["m2"]["e5"])) / 2)
    assert math.isnan(out["mean_abs_rho"]["L1"])
    assert all(math.isnan(v) for v in sensitivity(rows[:2])["rho"]["m2"].values())   # fewer than three runs
    assert sensitivity(rows[:3])["rho"]["m2"]["e1"] == pytest.approx(1.0)


def test_the_page_gives_per_controller_its_instability_statistics_and_sensitivities(tmp_path):
    from arm_flex2.studies.robustness import markdown
    centre = nominal({})
    reports = {f"s00{i}_pd": _report("", {**centre, "m2": 1.0 + 0.1 * i}, 0.02 + 0.001 * i, -0.0186)
               for i in (1, 2, 3)}
    reports["nominal_pd"] = _report("", centre, 0.0202, -0.0186)
    reports["s004_pd"] = _report("", {**centre, "k_s": 900.0}, 0.0, 0.0, code=3)
    table = study_table(reports, {"s005_pd": "exit 4: no answer"}, ("pd",), centre)
    lines = markdown(table, {"spread": 0.2, "seed": 7}, tmp_path / "robustness.png").split("\n")
    assert lines[0] == "# flex2: robustness of the three controllers to plant-model mismatch"
    assert lines[2].startswith("Plant parameters drawn independently, log-normal around the nominal values with "
                               "σ(ln) = 0.2 (median = nominal; 68 % of draws within ×/÷ 1.221): k_s = 450, "
                               "J = 0.0002, m1 = 1, m2 = 1, L1 = 0.8, L2 = 0.8, k_t = 0.8. Seed 7. ")
    pd = lines.index("## pd")
    assert lines[pd + 2] == ("Unstable (diverged, exit 3): 1 of 4 perturbed plants (25.0 %); failed for other "
                             "reasons (not counted): s005_pd.")
    assert lines[pd + 4] == "- s004_pd diverged: k_s +100 %, J +0 %, m1 +0 %, m2 +0 %, L1 +0 %, L2 +0 %, k_t +0 %"
    header = pd + 6
    assert lines[header] == ("| statistic | nominal | published (Table 3) | n | min | p5 | p25 | p50 | p75 | p95 "
                             "| max |") and lines[header + 1] == "|---" * 11 + "|"
    s = table["pd"]["stats"]["e1"]
    assert lines[header + 2] == (f"| e1 | 0.0202 | 0.02022 | 3 | 0.021 | {s['p5']:.4g} | {s['p25']:.4g} | 0.022 | "
                                 f"{s['p75']:.4g} | {s['p95']:.4g} | 0.023 |")
    assert lines[header + 6] == "| peak_current_A | 100 | – | 3 | 100 | 100 | 100 | 100 | 100 | 100 | 100 |"
    assert lines[header + 7] == "| final_current_A | 20 | – | 3 | 20 | 20 | 20 | 20 | 20 | 20 | 20 |"
    sens = lines.index("Sensitivity (Spearman ρ of the drawn value with |e|, stable runs; ranked by mean |ρ|):")
    assert lines[sens + 2] == "| rank | parameter | ρ with \\|e1\\| | ρ with \\|e5\\| |"
    assert lines[sens + 3] == "|---|---|---|---|" and lines[sens + 4] == "| 1 | m2 | +1.00 | – |"
    assert lines[sens + 5] == "| – | k_s | – | – |"
    assert lines[-4:] == ["Across the controllers, the parameters that matter most (mean |ρ|): m2 (1.00).", "",
                          "![distributions](robustness.png)", ""]
    assert not markdown(study_table({}, {}, ("pd",), centre), {}, None).endswith("png)\n")


def test_the_nominal_and_the_values_of_a_row():
    from arm_flex2.studies.robustness import _value
    row = {"errors": {"e1": 0.5}, "peak_current_A": 3.0, "final_current_A": 4.0}
    assert (_value(row, "e1"), _value(row, "peak_current_A"), _value(row, "final_current_A")) == (0.5, 3.0, 4.0)


def test_the_figure_has_a_box_per_controller_for_each_error_and_current(tmp_path, monkeypatch):
    from arm_analysis import report_writer
    from arm_flex2.studies import robustness as r
    centre = nominal({})
    reports = {f"s00{i}_{c}": _report("", {**centre, "m2": 1.0 + 0.1 * i}, 0.02 + 0.001 * i, -0.0186)
               for i in (1, 2) for c in ("pd", "pd_ff")}
    reports["nominal_pd"] = _report("", centre, 0.0202, -0.0186)
    table = study_table(reports, {}, ("pd", "pd_ff"), centre)
    saved = []
    save = report_writer.save_figure
    monkeypatch.setattr(r.report_writer, "save_figure", lambda fig, path: saved.append(fig) or save(fig, path))
    assert r.plot(table, tmp_path) == tmp_path / "robustness.png" and (tmp_path / "robustness.png").stat().st_size
    (fig,) = saved
    assert tuple(fig.get_size_inches()) == (18.0, 4.0) and len(fig.axes) == 6
    assert fig.get_suptitle() == ("flex2 robustness: window statistic and motor currents over the drawn plants "
                                  "(x: nominal)")
    assert [ax.get_title() for ax in fig.axes] == ["e1 [rad]", "e3 [rad]", "e5 [rad]", "e7 [rad]",
                                                   "peak_current_A [A]", "final_current_A [A]"]
    e1 = fig.axes[0]
    assert [t.get_text() for t in e1.get_xticklabels()] == ["pd", "pd_ff"]
    crosses = [line for line in e1.get_lines() if line.get_marker() == "x"]
    assert len(crosses) == 1 and list(crosses[0].get_xdata()) == [1] and list(crosses[0].get_ydata()) == [0.0202]
    assert crosses[0].get_color() == "red" and not e1.yaxis.get_major_formatter().get_useOffset()
    assert e1.xaxis.get_gridlines()[0].get_visible() and e1.xaxis.get_gridlines()[0].get_alpha() == 0.3
    medians = [line for line in e1.get_lines() if line.get_marker() != "x"]
    assert any(len(line.get_ydata()) == 2 and np.allclose(line.get_ydata(), 0.0215) for line in medians)   # median
    unstable = study_table({"s001_pd": _report("", centre, 0.0, 0.0, code=3)}, {}, ("pd",), centre)
    assert r.plot(unstable, tmp_path / "none") is None
