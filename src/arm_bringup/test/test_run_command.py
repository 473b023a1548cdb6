"""`arm run`'s arguments and what it says (arm_bringup.run_command): the progress bar on a terminal and on a pipe,
the domain announced, and the end of a run as the user reads it, with stand-ins for the run itself."""
import io
import types

import pytest

from arm_bringup import run_command, scenario_run
from arm_common.errors import Interrupted


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_the_arguments_and_their_defaults():
    args = run_command.parser().parse_args(["flex2-point"])
    assert (args.scenario, args.set, args.out, args.no_plots, args.animation, args.watch) == (
        "flex2-point", None, None, False, False, False)
    args = run_command.parser().parse_args(["x", "--set", "a=1", "--set", "b=2", "--out", "o", "--no-plots",
                                            "--animation", "--watch"])
    assert (args.set, args.out, args.no_plots, args.animation, args.watch) == (["a=1", "b=2"], "o", True, True, True)
    assert run_command.parser().prog == "arm run"


def test_on_a_terminal_the_bar_follows_the_sims_last_progress_line_and_ends_at_100(tmp_path):
    log = tmp_path / "sim.log"
    stream = Terminal()
    bar = run_command.ProgressBar(stream)
    bar(log)                                   # no log yet: nothing
    log.write_bytes(b"starting\n")
    bar(log)
    assert stream.getvalue() == ""
    log.write_bytes(b"x" * 500 + b"\nprogress 10/40\nprogress 20/40\n")
    bar(log)
    assert stream.getvalue() == f"\r[{'#' * 20:<40}]  50.0 % step 20/40"
    bar(log)                                   # the same step: drawn once
    assert stream.getvalue().count("\r") == 1
    bar.close(completed=True)
    assert stream.getvalue().endswith(f"\r[{'#' * 40}] 100.0 % step 40/40\n")


def test_on_a_pipe_the_bar_is_a_line_every_few_seconds(tmp_path, monkeypatch):
    clock = [100.0]
    monkeypatch.setattr(run_command.time, "monotonic", lambda: clock[0])
    stream = io.StringIO()
    bar = run_command.ProgressBar(stream)
    assert bar.enabled is False and bar.LINE_EVERY_S == 5.0
    bar.draw(1, 4)
    assert stream.getvalue() == ""             # not yet 5 s since the bar began
    clock[0] = 105.0
    bar.draw(2, 4)
    clock[0] = 106.0
    bar.draw(3, 4)
    assert stream.getvalue() == "progress: step 2/4 (50.0 %)\n"
    bar.draw(0, 0)
    bar.close()
    assert stream.getvalue() == "progress: step 2/4 (50.0 %)\n"
    bar.last = (3, 4)
    bar.close(completed=True)                  # the end is always said
    assert stream.getvalue().endswith("progress: step 4/4 (100.0 %)\n")


def test_the_domain_is_announced_with_the_commands_that_watch_it(capsys, monkeypatch):
    run_command.announce_domain(17, False, [])
    assert capsys.readouterr().err == ("ROS_DOMAIN_ID=17: watch it from another shell with `ROS_DOMAIN_ID=17 "
                                       "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ros2 topic echo /joint_states` or "
                                       "`arm watch --domain 17`\n")
    import arm_bringup.watch
    started = []
    monkeypatch.setattr(arm_bringup.watch, "Watcher", lambda domain: types.SimpleNamespace(
        start=lambda: started.append(domain) or "watcher"))
    watchers = []
    run_command.announce_domain(3, True, watchers)
    assert started == [3] and watchers == ["watcher"]


def run_of(tmp_path, code, states=5, phase="stepping", message="run complete"):
    return scenario_run.Run("flex2-point", "flex2", tmp_path / "bag", code, message, phase, 9, 1.25, states)


ARGS = types.SimpleNamespace(no_plots=True, animation=False)


def test_an_interrupted_run_says_what_was_kept(tmp_path):
    with pytest.raises(Interrupted) as stopped:
        run_command.report_run(run_of(tmp_path, 130), ARGS)
    assert str(stopped.value) == (f"stopped during stepping; 5 states recorded, the bag closed with its summary: "
                                  f"{tmp_path / 'bag'}; `arm analyze {tmp_path / 'bag'}` reads it; the same command "
                                  "starts the run again")
    with pytest.raises(Interrupted) as stopped:
        run_command.report_run(run_of(tmp_path, 130, states=0, phase="start-up"), ARGS)
    assert str(stopped.value) == (f"stopped during start-up; no step was recorded (node logs in "
                                  f"{tmp_path / '.bag.run' / 'logs'}); the same command starts the run again")


def test_a_run_without_a_step_says_where_its_logs_are_and_fails(tmp_path, capsys):
    assert run_command.report_run(run_of(tmp_path, 4, states=0, message="node 'sim' ended"), ARGS) == 4
    assert capsys.readouterr().err == (f"stack: node 'sim' ended (exit 4, ROS_DOMAIN_ID=9, 1.2 s)\nno step was "
                                       f"recorded; node logs in {tmp_path / '.bag.run' / 'logs'}\n")
    assert run_command.report_run(run_of(tmp_path, 0, states=0), ARGS) == 1   # ended well before step 0
    assert run_command.report_run(run_of(tmp_path, 2, states=5), ARGS) == 2   # a node refused its parameters


def test_a_run_with_steps_prints_its_report_and_keeps_its_code(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(scenario_run, "analysed", lambda run, plots: types.SimpleNamespace(
        **{**vars(run), "markdown": f"# report (plots {plots})"}))
    animated = []
    monkeypatch.setattr(run_command, "write_animation", lambda recording, folder: animated.append((recording, folder)))
    assert run_command.report_run(run_of(tmp_path, 3, message="sim diverged"), ARGS) == 3
    out, err = capsys.readouterr()
    assert out == "# report (plots False)\n" and animated == []
    assert err == (f"stack: sim diverged (exit 3, ROS_DOMAIN_ID=9, 1.2 s)\nanalysing the recording {tmp_path / 'bag'}"
                   f"...\nrecording and report: {tmp_path / 'bag'}\n")
    run_command.report_run(run_of(tmp_path, 0), types.SimpleNamespace(no_plots=False, animation=True))
    assert capsys.readouterr().out == "# report (plots True)\n" and animated == [(tmp_path / "bag", tmp_path / "bag")]


def test_the_animation_is_written_or_its_absence_explained(tmp_path, capsys, monkeypatch):
    import arm_analysis.animation
    monkeypatch.setattr(arm_analysis.animation, "write_animation", lambda recording, path: path)
    run_command.write_animation(tmp_path, tmp_path / "out")
    assert capsys.readouterr().err == f"animation: {tmp_path / 'out' / 'arm.gif'}\n"
    monkeypatch.setattr(arm_analysis.animation, "write_animation", lambda recording, path: None)
    run_command.write_animation(tmp_path, tmp_path)
    assert capsys.readouterr().err == "no animation: the recording has no /arm/markers (display_hz = 0?)\n"


def test_arm_run_launches_with_a_progress_bar_and_reports(tmp_path, capsys, monkeypatch):
    launched = []

    def launch_prepared(prepared, out, progress, on_domain):
        launched.append((prepared.scenario.overrides, out, progress, prepared.nodes[-1].params["progress_every_s"]))
        on_domain(5)
        return run_of(tmp_path, 0, states=0)
    monkeypatch.setattr(scenario_run, "launch_prepared", launch_prepared)
    args = run_command.parser().parse_args(["flex2-point", "--set", "controller=pd", "--out", str(tmp_path / "b")])
    assert run_command.cmd_run(args) == 1
    ((overrides, out, progress, every),) = launched
    assert (overrides, out, every) == ({"controller": "pd"}, tmp_path / "b", 0.5)
    assert isinstance(progress, run_command.ProgressBar)
    err = capsys.readouterr().err
    assert err.startswith(f"running flex2-point (controller=pd) -> {tmp_path / 'b'}\nROS_DOMAIN_ID=5: watch it")


def test_a_run_the_launcher_refused_is_one_error_line(tmp_path, capsys, monkeypatch):
    refused = scenario_run.Run("flex2-point", "flex2", tmp_path / "b", 1, "executable arm_sim/sim not found")
    monkeypatch.setattr(scenario_run, "launch_prepared", lambda prepared, out, progress, on_domain: refused)
    args = run_command.parser().parse_args(["flex2-point", "--out", str(tmp_path / "b"), "--set", "foxglove=true"])
    assert run_command.cmd_run(args) == 1
    assert capsys.readouterr().err == (f"running flex2-point (foxglove=True) -> {tmp_path / 'b'}\nFoxglove: open "
                                       "ws://127.0.0.1:8765 (read only)\nerror: executable arm_sim/sim not found\n")


def test_with_watch_the_live_view_replaces_the_bar_and_stops_with_the_run(tmp_path, monkeypatch):
    import arm_bringup.watch
    events = []

    class Watcher:
        def __init__(self, domain):
            events.append(f"watching {domain}")

        def start(self):
            return self

        def stop(self):
            events.append("stopped")
    monkeypatch.setattr(arm_bringup.watch, "Watcher", Watcher)

    def launch_prepared(prepared, out, progress, on_domain):
        events.append(f"progress {progress}")
        on_domain(8)
        raise KeyboardInterrupt
    monkeypatch.setattr(scenario_run, "launch_prepared", launch_prepared)
    with pytest.raises(KeyboardInterrupt):
        run_command.cmd_run(run_command.parser().parse_args(["flex2-point", "--watch", "--out", str(tmp_path / "b")]))
    assert events == ["progress None", "watching 8", "stopped"]


def test_an_out_that_exists_is_refused_before_a_word_of_the_run(tmp_path, capsys, monkeypatch):
    (tmp_path / "b").mkdir()
    monkeypatch.setattr(scenario_run, "launch_prepared", lambda *a, **k: pytest.fail("launched"))
    with pytest.raises(scenario_run.ArmError, match="exists already: choose another --out"):
        run_command.cmd_run(run_command.parser().parse_args(["flex2-point", "--out", str(tmp_path / "b")]))
    assert capsys.readouterr().err == ""
