"""Every failure of an `arm` command is one short line and a documented exit code, never a traceback."""
import subprocess
import sys

import pytest

from arm_common.errors import EXIT_BAD_INPUT, EXIT_INTERNAL, ArmError, run_guarded


def arm(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args], capture_output=True, text=True,
                          timeout=120, cwd=cwd)


def assert_one_line_error(proc, code, *words):
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    for word in words:
        assert word in lines[0]


@pytest.fixture
def bad_inputs(tmp_path):
    (tmp_path / "not.mcap").write_text("hello, not a recording\n")
    (tmp_path / "empty.mcap").write_bytes(b"")
    (tmp_path / "no_mcap").mkdir()
    return tmp_path


@pytest.mark.parametrize("command", ["analyze", "reindex", "info"])
@pytest.mark.parametrize("name, words", [("not.mcap", ("not.mcap", "is not an MCAP file")),
                                         ("empty.mcap", ("empty.mcap", "is empty")),
                                         ("no_mcap", ("no_mcap", "holds no .mcap")),
                                         ("missing", ("missing", "no recording at"))])
def test_a_path_without_a_recording_is_refused_in_one_line(bad_inputs, command, name, words):
    proc = arm(command, str(bad_inputs / name))
    assert_one_line_error(proc, EXIT_BAD_INPUT, f"arm {command}: error:", *words)


def test_an_unknown_scenario_and_a_bad_setting_name_what_to_change(tmp_path):
    assert_one_line_error(arm("run", "no-such-scenario"), EXIT_BAD_INPUT, "no-such-scenario", "arm list")
    assert_one_line_error(arm("run", "flex2-point", "--set", "Ts=-1", "--out", str(tmp_path / "x")),
                          EXIT_BAD_INPUT, "'Ts'", "-1")
    assert not (tmp_path / "x").exists()


def test_an_unwritable_out_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = arm("run", "flex2-point", "--set", "duration=0.01", "--out", str(blocker / "run"))
    assert proc.returncode == EXIT_BAD_INPUT
    assert "Traceback" not in proc.stderr and str(blocker) in proc.stderr


def test_the_boundary_logs_an_internal_error_and_names_the_log(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ARM_LOG_DIR", str(tmp_path))

    def broken():
        raise KeyError("a bug")
    assert run_guarded("run", broken) == EXIT_INTERNAL
    line = capsys.readouterr().err.strip()
    assert line.startswith("arm run: internal error: KeyError") and "\n" not in line
    log = next(tmp_path.glob("arm-run-*.log"))
    assert str(log) in line and "Traceback" in log.read_text() and "a bug" in log.read_text()


def test_an_arm_error_keeps_its_exit_code(capsys):
    def refused():
        raise ArmError("setting 'x' = 1 is invalid", exit_code=4)
    assert run_guarded("run", refused) == 4
    assert capsys.readouterr().err == "arm run: error: setting 'x' = 1 is invalid\n"


def test_help_lists_every_subcommand():
    out = arm("--help").stdout
    for command in ("run", "watch", "analyze", "sweep", "bench", "reindex", "info", "list"):
        assert f"    {command} " in out or f"    {command}\n" in out, command


def test_analyze_writes_a_folder_of_its_own_and_never_over_the_runs_report(tmp_path):
    import json
    from known_bags import write_bag
    bag = write_bag(tmp_path / "run")
    (bag / "report.json").write_text('{"written by": "arm run"}')
    first = arm("analyze", str(bag), "--json", "--no-plots")
    assert first.returncode == 0, first.stderr
    assert json.loads((bag / "report.json").read_text()) == {"written by": "arm run"}
    folders = sorted(bag.glob("analysis_*"))
    assert len(folders) == 1 and (folders[0] / "report.json").is_file() and (folders[0] / "report.md").is_file()
    report = json.loads(first.stdout)   # strict JSON: json.loads refuses nothing, so check the writer's note
    assert json.loads(folders[0].joinpath("report.json").read_text()) == report
    assert "NaN" not in first.stdout and "Infinity" not in first.stdout
    again = arm("analyze", str(bag), "--no-plots", "--out", str(folders[0]))
    assert_one_line_error(again, EXIT_BAD_INPUT, "exists already")


def test_a_bad_ros_domain_id_is_refused_before_anything_starts(tmp_path):
    import os
    env = {**os.environ, "ROS_DOMAIN_ID": "abc"}
    proc = subprocess.run([sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--out", str(tmp_path / "r")],
                          capture_output=True, text=True, timeout=120, env=env)
    assert_one_line_error(proc, EXIT_BAD_INPUT, "ROS_DOMAIN_ID", "'abc'", "[0, 232]")
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("domain", ["999", "-1", "abc"])
def test_arm_watch_refuses_a_domain_outside_what_dds_can_use_in_one_line(domain):
    """Fast DDS itself would print an RTPS port error and fail: the command names the option instead."""
    proc = subprocess.run([sys.executable, "-m", "arm_bringup.cli", "watch", "--domain", domain],
                          capture_output=True, text=True, timeout=120)
    assert_one_line_error(proc, EXIT_BAD_INPUT, "--domain", repr(domain), "[0, 232]")


def test_each_subcommand_parses_its_arguments_into_its_function():
    from arm_bringup import cli, run_command
    from arm_bringup.sweep import command as sweep_command
    p = cli.parser()
    run = p.parse_args(["run", "flex2-point", "--set", "Ts=0.002", "--no-plots"])
    assert (run.func, run.scenario, run.set, run.no_plots, run.watch) == (run_command.cmd_run, "flex2-point",
                                                                          ["Ts=0.002"], True, False)
    analyze = p.parse_args(["analyze", "bag", "--window", "1", "2.5", "--system", "flex2"])
    assert (analyze.func, analyze.window, analyze.system, analyze.json, analyze.out) == (
        cli.cmd_analyze, [1.0, 2.5], "flex2", False, None)
    play = p.parse_args(["play", "bag"])
    assert (play.func, play.rate, play.wait_for) == (cli.cmd_play, 1.0, [])
    assert p.parse_args(["play", "b", "--wait-for", "/a", "--wait-for", "/b"]).wait_for == ["/a", "/b"]
    assert p.parse_args(["watch", "--domain", "7"]).func is cli.cmd_watch
    assert p.parse_args(["sweep", "rpp-compare"]).func is sweep_command.cmd_sweep
    assert p.parse_args(["reindex", "b"]).func is cli.cmd_reindex and p.parse_args(["list"]).func is cli.cmd_list
    assert p.parse_args(["info", "b"]).func is cli.cmd_info
    with pytest.raises(SystemExit):
        p.parse_args(["watch"])                    # --domain is required


def test_another_packages_command_is_found_by_its_entry_point_and_gets_its_own_arguments(monkeypatch):
    from arm_bringup import cli
    assert cli.installed_commands()["bench"].value == "arm_devtools.bench:main"
    got = []

    class EntryPoint:
        def load(self):
            return lambda argv: got.append(argv) or 0
    monkeypatch.setattr(cli, "installed_commands", lambda: {"mine": EntryPoint()})
    assert cli.main(["mine", "--json", "x"]) == 0 and got == [["--json", "x"]]


def test_list_names_every_system_scenario_and_sweep(capsys):
    from arm_bringup import cli
    assert cli.cmd_list(None) == 0
    out = capsys.readouterr().out
    assert out.startswith("systems (the arm.systems entry points):\n  flex1 ")
    assert "\nscenarios (arm run NAME; every setting: docs/parameters.md):\nflex1-step" in out
    assert "flex2-point" in out and "settings: " in out
    assert "\nsweeps (arm sweep NAME): " in out and "rpp-compare" in out


def test_reindex_says_a_complete_recording_needs_nothing(tmp_path, capsys):
    from known_bags import write_bag

    from arm_bringup import cli
    bag = write_bag(tmp_path / "run")
    assert cli.main(["reindex", str(bag)]) == 0
    assert capsys.readouterr().out == f"{bag}: complete, nothing to do\n"


def test_info_prints_the_summary_of_a_split_bag(tmp_path, capsys):
    from known_bags import run_bag

    from arm_bringup import cli
    run_bag(tmp_path / "run", max_bag_duration=0.1)
    assert cli.main(["info", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "Files:             run_0.mcap, run_1.mcap, run_2.mcap" and "Messages:          331" in out
    assert sum(line.startswith("File:  ") for line in out) == 3
