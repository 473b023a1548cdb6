"""The flex2 robustness study: its draws, its plant-only settings and its statistics, from synthetic reports."""
import json
import math

import numpy as np
import pytest

from arm_analysis.flex2.robustness import PERTURBED, SWEEP, draw_plants, motor_current, nominal, study_table
from arm_analysis.flex2.published import TABLE3, published_for
from arm_common import system
from arm_common.parameters import ParameterError
from arm_models.flex2.parameters import is_table2_arm, plant_k_t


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


def test_a_plant_setting_that_is_no_model_parameter_is_refused():
    with pytest.raises(ParameterError, match="plant.Ts"):
        system.resolve("flex2", {**_point(), "plant.Ts": 0.01})


def test_the_twin_runs_the_drawn_plant_against_the_nominal_controller():
    short = {**_point(), "duration": 0.05, "controller": "pd"}
    # The published K reads no model: a plant-only k_s is then the same run as a shared one.
    assert np.array_equal(system.simulate("flex2", {**short, "plant.k_s": 300.0}).x,
                          system.simulate("flex2", {**short, "k_s": 300.0}).x)
    # An LQR designed on the model: with plant.k_s the design stays nominal, with k_s it follows.
    lqr = {**short, "gains": "lqr"}
    plant_only = system.simulate("flex2", {**lqr, "plant.k_s": 300.0}).x
    assert not np.array_equal(plant_only, system.simulate("flex2", {**lqr, "k_s": 300.0}).x)
    assert not np.array_equal(plant_only, system.simulate("flex2", lqr).x)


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


def test_the_currents_are_the_simulated_motors_own():
    # The recorded effort is the plant's k_t·U: a plant with k_t = 0.5 under a controller designed for 0.8.
    settings = {"k_t": 0.8, "plant.k_t": 0.5}
    assert plant_k_t(settings) == 0.5 and plant_k_t({"k_t": 0.7}) == 0.7 and plant_k_t({}) == 0.8
    report = {"settings": settings, "currents": {"peak_abs_A": [10.0, 20.0], "steady_A": [-15.0, 5.0]}}
    assert motor_current(report) == 20.0 and motor_current(report, "steady_A") == 15.0


def test_a_perturbed_arm_is_not_set_beside_table3():
    point = {"reference": "point", "variant": "published", "gains": "published", "m2": 1.0, "L2": 0.8,
             "controller": "pd"}
    assert published_for("flex2-point", point) is TABLE3["pd"]
    assert published_for("flex2-point", {**point, "plant.k_s": 450.0}) is TABLE3["pd"]   # Table 2's value
    assert published_for("flex2-point", {**point, "plant.k_s": 430.0}) is None
    assert not is_table2_arm({"plant.m1": 1.1}) and is_table2_arm({"k_t": 0.8})


def test_summary_is_markdown_and_strict_json(tmp_path):
    centre = nominal({})
    reports = {f"s00{i}_pd": _report("", {**centre, "m2": 1.0 + 0.1 * i}, 0.02 + 0.001 * i, -0.0186) for i in (1, 2)}
    text = SWEEP.summarize(reports, {}, tmp_path, sets={"controllers": "pd"})
    assert "## pd" in text and "| e1 |" in text and "Unstable (diverged, exit 3): 0 of 2" in text
    data = json.loads((tmp_path / "robustness.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    assert data["pd"]["sensitivity"]["rho"]["k_s"]["e1"] is None   # too few runs: null, not NaN
    assert (tmp_path / "robustness.png").stat().st_size > 0
