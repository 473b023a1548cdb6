"""The rrr stack without ROS: the plant adapter, settings → nodes (optimum, cache, errors), the numpy twin of the
closed loop, the report's reading of the source's metrics, and the Table 4 sweep."""
import math

import numpy as np
import pytest

from arm_common import scenarios, system
from arm_analysis.rrr.report import SWEEP, RrrRecording, analyse, consistency_checks, markdown, situation
from arm_bringup.systems.rrr import case_name, rrr_twin, optimiser_settings, rrr_nodes
from arm_common.motor_law import MotorLaw
from arm_common.parameters import ParameterError, validate
from arm_control.rrr.planning import TABLE4_CASES, plan, run_case, torque_metrics
from arm_common.system import get as get_system
from arm_sim.parameters import sim_schema
from arm_models.rrr.model import RrrParams, RrrPlant, inverse_dynamics

PUBLISHED = RrrParams(mass_matrix="published")


def settings(**overrides):
    return scenarios.load("rrr-square").with_overrides(overrides).settings


def by_name(nodes):
    return {n.name: n.params for n in nodes}


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ARM_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


# ------------------------------------------------------------------------------------------- plant ----------------


def test_plant_applies_k_t_times_the_held_current():
    config = validate(sim_schema("rrr"), {"system": "rrr", "command": "zoh", "k_t": 0.5, "q0": [0.3, 1.0, -0.5]})
    plant = get_system("rrr").make_plant(config)
    assert not plant.supports_policy and plant.motor_names == ("motor1", "motor2", "motor3")
    x0 = plant.initial_state()
    assert np.array_equal(x0, [0.3, 1.0, -0.5, 0.0, 0.0, 0.0])
    current = np.array([40.0, -8.0, 6.0])
    x1 = plant.step(x0, MotorLaw(current=current))
    assert np.array_equal(x1, RrrPlant().step(x0, 0.5 * current, 1e-3))
    q, qd, torque = plant.measure(x1, current)
    assert np.array_equal(q, x1[:3]) and np.array_equal(qd, x1[3:]) and np.array_equal(torque, 0.5 * current)


def test_plant_is_the_rigid_arm_whatever_the_planner_uses():
    assert "mass_matrix" not in {p.name for p in sim_schema("rrr")}
    assert get_system("rrr").make_plant(validate(sim_schema("rrr"), {"system": "rrr"})).plant.params.mass_matrix == "textbook"


# ------------------------------------------------------------------------------------------- stack ----------------


def test_case_1a_nodes_carry_the_planners_inputs():
    nodes = system.resolve("rrr", settings(case="1a", mass_matrix="published"))
    assert [n.name for n in nodes] == ["rrr_reference", "rrr_controller", "current_driver", "sim"]
    p = by_name(nodes)
    ref, sim, drv = p["rrr_reference"], p["sim"], p["current_driver"]
    assert (ref["method"], ref["k"], ref["alpha_1a"], ref["mass_matrix"]) == ("local_weighted", 0.0, 0.0, "published")
    assert drv["command"] == sim["command"] == "zoh" and drv["use_feedforward"] is False
    assert sim["system"] == "rrr" and sim["wait_for_nodes"] == "rrr_reference,rrr_controller,current_driver,recorder"
    assert round(sim["duration"] / sim["Ts"]) == 2001  # a step for every planned sample t_0 … t_2000
    offline = run_case("1a", PUBLISHED).trajectory
    again = plan(ref["method"], ref["k"], ref["alpha_1a"], ref["later_alphas"], PUBLISHED, dt=ref["Ts"],
                 duration=ref["duration"])
    assert np.array_equal(again.tau, offline.tau) and np.array_equal(again.q, offline.q)
    assert np.array_equal(sim["q0"], offline.q[0])
    assert again.E == pytest.approx(51.03, rel=5e-3)


def test_case_5_passes_its_vertex_orientations():
    p = by_name(system.resolve("rrr", settings(case="5b")))["rrr_reference"]
    assert p["method"] == "nonredundant"
    assert np.allclose(np.degrees([p["alpha_1a"], *p["later_alphas"]]), [15.0, 60.0, 45.0, 22.5, 18.0])


def test_user_overrides_of_k_and_alpha():
    p = by_name(rrr_nodes(settings(case="2c", k=0.25, alpha_1a_deg=-10.0)))["rrr_reference"]
    assert p["k"] == 0.25 and p["alpha_1a"] == math.radians(-10.0) and p["method"] == "local_unweighted"


@pytest.mark.parametrize("overrides, name, allowed", [
    ({"alpha_1a_deg": -30.0}, "alpha_1a_deg", "[-24.295, 114.295] deg"),
    ({"alpha_1a_deg": 120.0}, "alpha_1a_deg", "[-24.295, 114.295] deg"),
    ({"case": "1h", "alpha_1a_deg": 5.0}, "alpha_1a_deg", "optimises the orientation"),
    ({"case": "1b", "k": 0.5}, "k", "optimises k"),
    ({"case": "5a", "k": 0.5}, "k", "no gravity weight"),
    ({"k": 1.5}, "k", "[0.0, 1.0]"),
    ({"case": "6a"}, "case", "'1a'"),
    ({"duration": 0.0015}, "duration", "multiple of Ts"),
    ({"mass_matrix": "matlab"}, "mass_matrix", "'published'"),
    ({"opt_population": 1}, "opt_population", "[4, 100000]"),
])
def test_bad_settings_name_the_parameter_and_its_range(overrides, name, allowed):
    with pytest.raises(ParameterError) as err:
        system.resolve("rrr", settings(**overrides))
    assert err.value.name == name and allowed in str(err.value)


def test_unknown_or_derived_settings_are_refused():
    with pytest.raises(ParameterError, match="'Kp'"):
        rrr_nodes({**settings(), "Kp": 3.0})
    with pytest.raises(ParameterError, match="'q0'"):  # the stack sets the start from the case
        rrr_nodes({**settings(), "q0": [0.0, 0.0, 0.0]})


def test_node_parameters_reach_every_node_that_declares_them():
    p = by_name(rrr_nodes({**settings(), "masses": [5.0, 2.0, 1.5], "friction": [0.1, 0.1, 0.1], "omega_n": 20.0,
                           "watchdog_s": 5.0}))
    assert p["rrr_reference"]["masses"] == p["rrr_controller"]["masses"] == p["sim"]["masses"] == [5.0, 2.0, 1.5]
    assert p["sim"]["friction"] == [0.1] * 3 and p["rrr_controller"]["omega_n"] == 20.0
    assert p["current_driver"]["watchdog_s"] == 5.0


def test_yaml_integer_cases_are_table_4_names():
    assert case_name(3) == "3" and case_name("5a") == "5a"
    with pytest.raises(ParameterError):
        case_name(True)


def test_optimising_case_runs_first_prints_and_is_cached(cache, capsys):
    tiny = settings(case="2g", mass_matrix="published", duration=0.5, opt_generations=2, opt_population=8,
                    opt_polish_iterations=0)
    first = by_name(rrr_nodes(tiny))["rrr_reference"]
    err = capsys.readouterr().err
    assert "DE generation 1" in err and "optimum alpha_1A" in err and "(optimised)" in err
    assert (cache / "rrr_optimum_cache.json").exists()
    second = by_name(rrr_nodes(tiny))["rrr_reference"]
    assert "from the cache" in capsys.readouterr().err
    assert second == first and first["k"] == 0.0
    direct = run_case("2g", PUBLISHED, duration=0.5, settings=optimiser_settings(
        {"opt_generations": 2, "opt_population": 8, "opt_polish_iterations": 0, "opt_seed": 0}))
    assert first["alpha_1a"] == direct.alpha_1a  # the optimum itself reaches the node


def test_non_optimising_case_writes_no_cache(cache):
    rrr_nodes(settings(case="1c"))
    assert not cache.exists()


def test_reference_hands_out_samples_not_interpolations():
    tr = plan("local_weighted", 0.0, 0.0, [0.0] * 4, duration=0.01)
    assert [tr.index_at(t) for t in (-1.0, 0.0, 0.0049, 0.005, 0.01, 5.0)] == [0, 0, 5, 5, 10, 10]


# -------------------------------------------------------------------------------------------- twin ----------------


@pytest.fixture(scope="module")
def twin_1a():
    nodes = system.resolve("rrr", settings(case="1a", k_t=0.5, duration=0.6))
    return by_name(nodes), rrr_twin(nodes)


def test_twin_tracks_the_reference_and_applies_the_inverse_dynamics(twin_1a):
    params, twin = twin_1a
    tr = twin.extra["trajectory"]
    assert len(twin.t) == 602 and len(twin.current) == 601
    assert np.max(np.abs(twin.x[:601, :3] - tr.q)) < 1e-3  # the O(dt) floor of the Euler-planned reference
    applied = params["sim"]["k_t"] * twin.current
    ideal = inverse_dynamics(tr.q, tr.qd, tr.qdd, RrrParams())
    assert np.max(np.abs(applied - ideal)) < 0.5  # the PD part stays small on the reference
    assert torque_metrics(applied)[0] == pytest.approx(tr.E, rel=2e-3)


def test_twin_recovers_from_an_initial_offset():
    nodes = system.resolve("rrr", settings(case="1a", duration=0.5))
    start = [n for n in nodes if n.name == "sim"][0]
    start.params["q0"] = (np.array(start.params["q0"]) + 0.05).tolist()
    twin = rrr_twin(nodes)
    error = np.abs(twin.x[:501, :3] - twin.extra["trajectory"].q).max(axis=1)
    assert error[0] == pytest.approx(0.05) and error[-1] < 2e-3


# ------------------------------------------------------------------------------------------ report ----------------


def recording_from_twin(params, twin, case="1a", run_settings=None):
    tr = twin.extra["trajectory"]
    n = len(tr.t)
    return RrrRecording(tr.t, tr.q, tr.qd, tr.qdd, tr.tau, twin.x[:n, :3], twin.x[:n, 3:],
                        params["sim"]["k_t"] * twin.current[:n], n,
                        {"scenario": "rrr-square", "settings": run_settings or settings(case=case), "nodes": params},
                        [], False, "")


def test_report_gives_the_source_metrics_of_both_torques(twin_1a):
    params, twin = twin_1a
    report = analyse(recording_from_twin(params, twin, run_settings=settings(duration=0.6)))
    E, tau_max = torque_metrics(twin.extra["trajectory"].tau)
    assert report["E"] == E and report["tau_max"] == tau_max.tolist()
    applied = torque_metrics(params["sim"]["k_t"] * twin.current)
    assert report["E_applied"] == applied[0]
    assert report["published"] is None  # a shortened run is not the printed case
    assert report["mass_matrix"] == "textbook" and report["plant_mass_matrix"] == "textbook"
    assert report["tracking"]["joint_max_rad"] < 1e-3 and report["tracking"]["ee_max_m"] < 2e-3
    assert "| planned (reference) |" in markdown(report)


def test_report_compares_with_the_visible_row_only_for_the_printed_case():
    nodes = system.resolve("rrr", settings(case="1a", mass_matrix="published"))
    params = by_name(nodes)
    twin = rrr_twin(nodes)
    report = analyse(recording_from_twin(params, twin, run_settings=settings(mass_matrix="published")))
    assert abs(report["published"]["E_relative_difference"]) < 5e-3
    assert report["mass_matrix"] == "published"
    text = markdown(report)
    assert "published (Table 4) | 51.03 | 82.63 | 32.31 | 8.77" in text


# ------------------------------------------------------------------------------------------- sweep ----------------


def test_sweep_runs_every_case_with_the_published_matrix_by_default():
    runs = SWEEP.runs({})
    assert [r.overrides["case"] for r in runs] == list(TABLE4_CASES) and len(runs) == 21
    assert all(r.scenario == "rrr-square" and r.overrides["mass_matrix"] == "published" for r in runs)
    assert SWEEP.runs({"mass_matrix": "textbook", "opt_generations": 5})[0].overrides["opt_generations"] == 5
    with pytest.raises(ValueError, match="case"):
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
