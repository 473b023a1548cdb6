"""Scenario files (arm_common.scenarios): named settings and the analysis window, found in the systems'
packages, overridden by `--set key=value`."""
import math
from pathlib import Path

import pytest

from arm_common import scenarios, system
from arm_common.scenarios import Scenario, load, package_scenario_dirs, parse_sets, parse_value

SRC = Path(__file__).resolve().parents[2]


def test_set_values_are_yaml_1_1_scalars():
    assert parse_value("1.0e-3") == 0.001 and parse_value("1e-3") == "1e-3"   # YAML 1.1: a dot makes the number
    assert parse_value("20") == 20 and parse_value("true") is True
    assert parse_value("pd_ff") == "pd_ff" and parse_value(".inf") == math.inf
    assert parse_value("[1.0, 2]") == [1.0, 2]


def test_set_pairs_split_at_the_first_equals_sign_and_a_pair_without_one_is_refused():
    assert parse_sets(["Ts=1.0e-4", " layout = a+b,c", "name=x=y"]) == {"Ts": 1e-4, "layout": "a+b,c", "name": "x=y"}
    assert parse_sets([]) == {}
    with pytest.raises(ValueError) as err:
        parse_sets(["Ts=1.0e-4", "duration"])
    assert str(err.value) == "--set expects key=value, got 'duration'"


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_a_scenario_file_by_path_gives_its_settings_and_window(tmp_path):
    f = write(tmp_path / "mine.yaml", "name: mine\nsystem: flex1\ndescription: a test\n"
                                     "settings: {Ts: 0.002, duration: 1.0}\nwindow: [0.5, 1]\n")
    s = load(str(f))
    assert (s.name, s.system, s.description, s.source) == ("mine", "flex1", "a test", f)
    assert s.settings == {"Ts": 0.002, "duration": 1.0} and s.overrides == {}
    assert s.window == (0.5, 1.0) and all(isinstance(v, float) for v in s.window)


def test_without_a_window_or_a_description_the_whole_run_is_analysed(tmp_path):
    s = load(str(write(tmp_path / "bare.yaml", "name: bare\nsystem: flex1\nsettings: {Ts: 0.002}\n")))
    assert s.window == (0.0, math.inf) and s.description == ""


def test_a_scenario_by_name_is_found_in_its_systems_package():
    s = load("flex1-step")
    assert s.system == "flex1" and s.name == "flex1-step" and s.settings["setpoint"] == 1.0
    assert s.source.name == "flex1-step.yaml" and s.window == (0.0, math.inf)


def test_an_unknown_scenario_says_where_to_look():
    with pytest.raises(FileNotFoundError) as err:
        load("no-such-scenario")
    assert str(err.value) == "no scenario 'no-such-scenario'; try `arm list`"


def test_overrides_are_merged_over_the_files_settings_and_kept_apart():
    base = Scenario("s", "flex1", "d", {"Ts": 0.001, "duration": 3.0}, (0.0, 3.0), Path("s.yaml"))
    once = base.with_overrides({"duration": 0.2})
    twice = once.with_overrides({"Ts": 0.005})
    assert twice.settings == {"Ts": 0.005, "duration": 0.2} and twice.overrides == {"duration": 0.2, "Ts": 0.005}
    assert (twice.name, twice.system, twice.description, twice.window, twice.source) == \
        ("s", "flex1", "d", (0.0, 3.0), Path("s.yaml"))
    assert base.settings == {"Ts": 0.001, "duration": 3.0} and base.overrides == {}


def test_a_package_has_its_source_folder_and_its_installed_copy():
    dirs = package_scenario_dirs("arm_flex1")
    assert dirs[0] == SRC / "arm_flex1" / "scenarios"
    from ament_index_python.packages import get_package_share_directory
    assert dirs[1:] == [Path(get_package_share_directory("arm_flex1")) / "scenarios"]


def test_a_package_without_scenarios_or_not_installed_has_none():
    assert package_scenario_dirs("arm_common") == []
    assert package_scenario_dirs("no_such_package_anywhere") == []


def test_every_systems_folders_are_searched_once():
    dirs = scenarios.scenario_dirs()
    assert len(dirs) == len(set(dirs))
    for s in system.registry().values():
        assert all(d in dirs for d in package_scenario_dirs(s.scenarios)), s.name


def test_every_scenario_is_listed_once_though_two_folders_hold_it():
    listed = scenarios.available()
    names = [s.name for s in listed]
    on_disk = {f.stem for s in system.registry().values() for f in (SRC / s.scenarios / "scenarios").glob("*.yaml")}
    assert len(names) == len(set(names)) and set(names) == on_disk
    assert {"flex1-step", "flex2-point"} <= set(names)
    assert all(s.system in system.names() for s in listed)
