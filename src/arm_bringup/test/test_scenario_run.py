"""Running a scenario from Python (arm_bringup.scenario_run): a bad scenario or setting refused before anything
starts, the run's folder and domain, the launch (a stand-in here: the real one is test_launcher's and the
integration tests'), how the run ended, and its analysis only when there is a step to analyse."""
from pathlib import Path

import pytest
import yaml

from arm_bringup import scenario_run
from arm_bringup.launch_error import LaunchError
from arm_bringup.launcher import LaunchResult
from arm_common.errors import ArmError


def test_a_scenario_is_resolved_into_checked_nodes_with_nothing_started(monkeypatch):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    monkeypatch.delenv("ARM_ROS_DOMAIN_ID", raising=False)
    prepared = scenario_run.prepare("flex2-point", {"controller": "pd"})
    assert prepared.scenario.name == "flex2-point" and prepared.scenario.overrides == {"controller": "pd"}
    assert [n.name for n in prepared.nodes] == ["reference", "lqr_pid", "current_driver", "sim"]
    assert (prepared.viewer, prepared.layout, prepared.domain) == (None, "distributed", None)
    sim = prepared.nodes[-1]
    default = next(p.default for p in sim.schema if p.name == "progress_every_s")
    assert sim.params["progress_every_s"] == default        # no progress bar asked for: the sim's own


def test_a_progress_bar_asks_the_sim_for_its_progress_lines_and_foxglove_adds_its_bridge(monkeypatch):
    monkeypatch.setenv("ARM_ROS_DOMAIN_ID", "12")
    prepared = scenario_run.prepare("flex2-point", {"foxglove": True, "layout": "composed"}, progress_every_s=0.5)
    sim = prepared.nodes[-1]
    assert sim.name == "sim" and sim.params["progress_every_s"] == 0.5
    assert all("progress_every_s" not in n.params for n in prepared.nodes[:-1])
    assert prepared.viewer.executable == "foxglove_bridge" and prepared.layout == "composed"
    assert prepared.domain == 12


@pytest.mark.parametrize("scenario, settings, says", [
    ("no-such-scenario", {}, "no-such-scenario"),
    ("flex2-point", {"Ts": -1.0}, "'Ts'"),
    ("flex2-point", {"compose": "yes"}, "setting 'compose' = 'yes' is invalid"),
    ("flex2-point", {"foxglove": True, "foxglove_port": 0}, "foxglove_port")])
def test_a_bad_scenario_or_setting_is_refused_with_exit_2(scenario, settings, says):
    with pytest.raises(ArmError) as refused:
        scenario_run.prepare(scenario, settings)
    assert refused.value.exit_code == 2 and says in str(refused.value)


def test_the_default_out_names_the_scenario_the_time_and_the_overrides(monkeypatch, tmp_path):
    monkeypatch.setenv("ARM_BAGS_DIR", str(tmp_path))
    monkeypatch.setattr(scenario_run.time, "strftime", lambda fmt: "20260101-120000")
    scn = scenario_run.prepare("flex2-point", {"controller": "pd", "Ts": 0.002}).scenario
    assert scenario_run.default_out(scn) == tmp_path / "flex2-point_20260101-120000_Ts-0.002_controller-pd"
    plain = scenario_run.prepare("flex2-point").scenario
    assert scenario_run.default_out(plain) == tmp_path / "flex2-point_20260101-120000"
    odd = plain.with_overrides({"reference": "a b/c" * 40})
    name = scenario_run.default_out(odd).name
    assert len(name) == 150 and "/" not in name and " " not in name and name.startswith("flex2-point_2026")


@pytest.mark.parametrize("text, ok", [("0", True), ("232", True), ("233", False), ("-1", False), ("abc", False),
                                      ("", False), ("7", True)])
def test_a_domain_is_an_integer_dds_can_use(text, ok):
    if ok:
        assert scenario_run.checked_domain(text, "--domain") == int(text)
    else:
        with pytest.raises(ArmError) as refused:
            scenario_run.checked_domain(text, "--domain")
        assert str(refused.value) == f"--domain = {text!r} is invalid: allowed an integer in [0, 232]"


def test_the_users_domain_comes_from_arm_ros_domain_id_first(monkeypatch):
    monkeypatch.delenv("ARM_ROS_DOMAIN_ID", raising=False)
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    assert scenario_run.chosen_domain() is None
    monkeypatch.setenv("ROS_DOMAIN_ID", " 5 ")
    assert scenario_run.chosen_domain() == 5
    monkeypatch.setenv("ARM_ROS_DOMAIN_ID", "6")
    assert scenario_run.chosen_domain() == 6
    monkeypatch.setenv("ARM_ROS_DOMAIN_ID", "x")
    with pytest.raises(ArmError, match="environment variable ARM_ROS_DOMAIN_ID = 'x' is invalid"):
        scenario_run.chosen_domain()
    monkeypatch.setenv("ARM_ROS_DOMAIN_ID", "")
    monkeypatch.setenv("ROS_DOMAIN_ID", "")
    assert scenario_run.chosen_domain() is None


def test_the_recorded_states_are_counted_from_the_bags_metadata(tmp_path):
    from known_bags import N, write_bag
    bag = write_bag(tmp_path / "run")
    assert scenario_run.recorded_states(bag) == N + 1      # the state of stamp 5 was sent twice
    assert scenario_run.recorded_states(tmp_path / "none") == 0
    (tmp_path / "odd").mkdir()
    (tmp_path / "odd" / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": {}}))
    assert scenario_run.recorded_states(tmp_path / "odd") == 0
    (tmp_path / "odd" / "metadata.yaml").write_text("{: not yaml")
    assert scenario_run.recorded_states(tmp_path / "odd") == 0


@pytest.fixture
def launched(monkeypatch):
    """A stand-in launcher: it notes what it was given and returns `result` (or raises it)."""
    calls = []

    def stand_in(result):
        def launch(nodes, out, run_info, progress=None, layout="distributed", domain=None, on_domain=None):
            calls.append({"nodes": [n.name for n in nodes], "out": out, "run_info": run_info, "layout": layout,
                          "domain": domain, "progress": progress, "on_domain": on_domain})
            if isinstance(result, Exception):
                raise result
            return result
        monkeypatch.setattr(scenario_run, "launch", launch)
        monkeypatch.setattr(scenario_run, "find_executable", lambda package, executable: Path(package, executable))
        return calls
    return stand_in


def test_a_node_whose_executable_no_workspace_has_is_refused_before_anything_is_written(launched, monkeypatch,
                                                                                       tmp_path):
    calls = launched(LaunchResult(0, 42, 1.5))
    looked_up = []

    def find(package, executable):
        looked_up.append(f"{package}/{executable}")
        if package == "my_controllers":
            raise LaunchError(f"executable {package}/{executable} not found", 2)
        return Path(package, executable)
    monkeypatch.setattr(scenario_run, "find_executable", find)
    prepared = scenario_run.prepare("flex2-point", {"controller_node": "my_controllers/link_pd"})
    run = scenario_run.launch_prepared(prepared, tmp_path / "run")
    assert (run.exit_code, run.message) == (2, "executable my_controllers/link_pd not found")
    assert looked_up == ["arm_control/reference", "my_controllers/link_pd"]
    assert calls == [] and not (tmp_path / "run").exists()


def test_a_prepared_run_is_launched_with_its_account_and_the_bridge_before_the_sim(launched, tmp_path):
    calls = launched(LaunchResult(3, 42, 1.5, message="sim ended the run with exit code 3: diverged", phase="stepping"))
    prepared = scenario_run.prepare("flex2-point", {"foxglove": True, "controller": "pd"})
    run = scenario_run.launch_prepared(prepared, tmp_path / "deeper" / "run", progress=print, on_domain=len)
    assert (run.scenario, run.system, run.out, run.exit_code, run.message, run.phase, run.domain, run.wall_s,
            run.states, run.report, run.markdown) == (
        "flex2-point", "flex2", tmp_path / "deeper" / "run", 3, "sim ended the run with exit code 3: diverged",
        "stepping", 42, 1.5, 0, None, "")
    (call,) = calls
    assert call["nodes"] == ["reference", "lqr_pid", "current_driver", "foxglove_bridge", "sim"]
    assert (call["progress"], call["on_domain"], call["layout"], call["domain"]) == (print, len, "distributed",
                                                                                     prepared.domain)
    info = call["run_info"]
    assert (info["scenario"], info["system"], info["overrides"], info["window"]) == (
        "flex2-point", "flex2", {"foxglove": True, "controller": "pd"}, list(prepared.scenario.window))
    assert info["settings"] == prepared.scenario.settings
    assert info["nodes"] == {n.name: n.params for n in prepared.nodes}
    assert (tmp_path / "deeper").is_dir()


def test_an_out_that_exists_is_refused_and_a_refused_launch_is_a_run_with_its_code(launched, tmp_path):
    launched(LaunchError("executable arm_sim/sim not found", 1))
    prepared = scenario_run.prepare("flex2-point")
    (tmp_path / "there").mkdir()
    with pytest.raises(ArmError, match="exists already: choose another --out"):
        scenario_run.launch_prepared(prepared, tmp_path / "there")
    run = scenario_run.launch_prepared(prepared, tmp_path / "new")
    assert (run.exit_code, run.message, run.domain, run.states) == (1, "executable arm_sim/sim not found", None, 0)


def test_a_run_is_analysed_only_when_it_recorded_a_step_and_was_not_refused_or_interrupted(monkeypatch, tmp_path):
    import arm_analysis
    analysed = []

    class Module:
        @staticmethod
        def markdown(report):
            return f"# report {report['n']}"
    monkeypatch.setattr(arm_analysis, "analyze", lambda out, plots, system_name: analysed.append(
        (out, plots, system_name)) or ({"n": 1}, Module))
    run = scenario_run.Run("flex2-point", "flex2", tmp_path, 0, "run complete", states=10)
    done = scenario_run.analysed(run, plots=False)
    assert (done.report, done.markdown) == ({"n": 1}, "# report 1") and analysed == [(tmp_path, False, "flex2")]
    for code, states in ((0, 0), (2, 10), (130, 10)):
        skipped = scenario_run.Run("flex2-point", "flex2", tmp_path, code, "", states=states)
        assert scenario_run.analysed(skipped) is skipped
    assert len(analysed) == 1
    diverged = scenario_run.analysed(scenario_run.Run("s", "flex2", tmp_path, 3, "", states=4))
    assert diverged.report == {"n": 1}


def test_run_prepares_launches_and_analyses(launched, monkeypatch, tmp_path):
    calls = launched(LaunchResult(0, 7, 2.0, message="run complete", phase="shutdown"))
    monkeypatch.setenv("ARM_BAGS_DIR", str(tmp_path / "bags"))
    monkeypatch.setattr(scenario_run, "analysed", lambda run, plots: (run, plots))
    run, plots = scenario_run.run("flex2-point", {"controller": "pd"}, plots=False)
    assert plots is False and run.exit_code == 0 and run.out.parent == tmp_path / "bags"
    assert calls[0]["out"] == run.out and run.out.name.startswith("flex2-point_")
    run, _ = scenario_run.run("flex2-point", out=str(tmp_path / "mine"))
    assert run.out == tmp_path / "mine"


def test_the_package_offers_run_without_loading_the_launcher(monkeypatch):
    import arm_bringup
    got = []
    monkeypatch.setattr(scenario_run, "run", lambda scenario, settings, out, **options: got.append(
        (scenario, settings, out, options)) or "a run")
    assert arm_bringup.run("flex2-point", {"Ts": 0.001}, "/o", plots=False) == "a run"
    assert got == [("flex2-point", {"Ts": 0.001}, "/o", {"plots": False})]
    import subprocess
    import sys
    loaded = subprocess.run([sys.executable, "-c", "import sys, arm_bringup; print('arm_bringup.launcher' in "
                             "sys.modules, callable(arm_bringup.run))"], capture_output=True, text=True, check=True)
    assert loaded.stdout.split() == ["False", "True"]
