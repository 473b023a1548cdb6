"""`arm sweep`'s command line (arm_bringup.sweep.command): its arguments, the study's own options, one-line errors,
the resume command after an interruption, and the exit code; the sweep itself is a stand-in here."""
import argparse
import signal
import threading

import pytest

from arm_bringup.sweep import command
from arm_bringup.sweep.ledger import Ledger, SweepResult


def parse(*argv):
    p = argparse.ArgumentParser()
    command.add_arguments(p)
    return p.parse_args(list(argv))


def test_the_arguments_and_their_defaults():
    args = parse("flex2-thesis")
    assert (args.name, args.jobs, args.set, args.out, args.results, args.scheduler, args.samples, args.seed,
            args.no_plots) == ("flex2-thesis", None, None, None, None, None, None, None, False)
    args = parse("x", "--jobs", "3", "--set", "a=1", "--set", "b=2", "--samples", "5", "--seed", "7", "--no-plots")
    assert (args.jobs, args.set, args.samples, args.seed, args.no_plots) == (3, ["a=1", "b=2"], 5, 7, True)


def test_the_resume_command_repeats_every_choice():
    args = parse("flex2-robustness", "--jobs", "2", "--samples", "8", "--seed", "1", "--scheduler", "tcp://h:1",
                 "--set", "duration=2", "--no-plots")
    assert command.resume_command(args, "/o", "/r") == (
        "arm sweep flex2-robustness --out /o --results /r --jobs 2 --scheduler tcp://h:1 --samples 8 --seed 1 "
        "--set duration=2 --no-plots")
    assert command.resume_command(parse("rpp-compare"), "/o", "/o") == "arm sweep rpp-compare --out /o"


def test_the_studys_options_join_the_sets_and_one_it_does_not_take_is_refused(monkeypatch):
    monkeypatch.setattr(command, "load_sweep", lambda name: type("S", (), {"options": ("samples",)})())
    assert command.chosen_sets(parse("s", "--set", "a=1", "--samples", "4")) == {"a": 1, "samples": 4}
    with pytest.raises(ValueError, match=r"^sweep 's' takes no --seed$"):
        command.chosen_sets(parse("s", "--seed", "4"))
    monkeypatch.setattr(command, "load_sweep", lambda name: object())   # no options at all
    with pytest.raises(ValueError, match="takes no --samples"):
        command.chosen_sets(parse("s", "--samples", "4"))
    assert command.chosen_sets(parse("s")) == {}


def test_a_flag_the_study_does_not_take_is_refused(capsys):
    from arm_bringup.cli import main
    assert main(["sweep", "rpp-compare", "--samples", "3", "--out", "/nonexistent/never"]) == 2
    assert "takes no --samples" in capsys.readouterr().err


def test_a_diverged_run_is_a_result_and_a_failed_run_fails_the_sweep():
    done = {"a": {"status": "complete", "exit_code": 0}, "b": {"status": "failed", "exit_code": 3}}
    assert command.sweep_exit_code(done) == 0
    assert command.sweep_exit_code({**done, "c": {"status": "failed", "exit_code": 4}}) == 4
    assert command.sweep_exit_code({**done, "d": {"status": "failed", "exit_code": None}}) == 4   # worker kept dying
    assert command.sweep_exit_code({"e": {"status": "interrupted", "exit_code": None}}) == 0


@pytest.fixture
def sweep(monkeypatch, tmp_path):
    """`arm sweep` over a stand-in for run_sweep that returns `result` (or raises it), noting how it was called."""
    calls = []
    monkeypatch.setattr(command, "load_sweep", lambda name: type("S", (), {"options": ("samples", "seed")})())

    def run(result):
        def run_sweep(name, out, jobs, sets, plots, progress, scheduler, results):
            calls.append((name, out, jobs, sets, plots, scheduler, results))
            progress("a progress line")
            if isinstance(result, BaseException):
                raise result
            return result
        monkeypatch.setattr(command, "run_sweep", run_sweep)
        return calls
    return run


def result_of(tmp_path, entries, interrupted=False):
    (tmp_path / "summary.md").write_text("# the summary\n")
    return SweepResult(tmp_path / "summary.md", {}, interrupted, Ledger(len(entries), entries))


def test_a_sweep_prints_its_summary_and_exits_with_its_runs(sweep, tmp_path, capsys):
    calls = sweep(result_of(tmp_path, {"a": {"status": "failed", "exit_code": 4}}))
    args = parse("s", "--out", str(tmp_path / "o"), "--jobs", "2", "--set", "k=v", "--samples", "3", "--no-plots")
    assert command.cmd_sweep(args) == 4
    assert calls == [("s", tmp_path / "o", 2, {"k": "v", "samples": 3}, False, None, tmp_path / "o")]
    out, err = capsys.readouterr()
    assert out == "# the summary\n\n" and err == f"a progress line\nsweep written to {tmp_path / 'o'}\n"


def test_the_default_out_is_under_bags_and_results_default_to_it(sweep, tmp_path, monkeypatch):
    monkeypatch.setenv("ARM_BAGS_DIR", str(tmp_path / "bags"))
    calls = sweep(result_of(tmp_path, {}))
    assert command.cmd_sweep(parse("s", "--results", str(tmp_path / "r"))) == 0
    (_, out, _, _, plots, _, results), = calls
    assert out.parent == tmp_path / "bags" and out.name.startswith("s_") and len(out.name) == len("s_20260101-120000")
    assert results == tmp_path / "r" and plots is True


def test_a_bad_input_is_one_line_and_exit_2(sweep, tmp_path, capsys):
    sweep(ValueError("no Dask scheduler at tcp://x: refused"))
    assert command.cmd_sweep(parse("s", "--out", str(tmp_path))) == 2
    assert capsys.readouterr().err.endswith("\narm sweep: error: no Dask scheduler at tcp://x: refused\n")
    sweep(FileNotFoundError("no scenario"))
    assert command.cmd_sweep(parse("s", "--out", str(tmp_path))) == 2


def test_an_interrupted_sweep_says_what_it_kept_and_how_to_resume(sweep, tmp_path, capsys):
    entries = {"a": {"status": "complete"}, "b": {"status": "failed"}, "c": {"status": "interrupted"}}
    sweep(result_of(tmp_path, entries, interrupted=True))
    assert command.cmd_sweep(parse("s", "--out", str(tmp_path))) == 130
    assert capsys.readouterr().err.endswith(
        f"interrupted: kept 2 of 3 finished runs in {tmp_path}, summary in {tmp_path}; resume with: arm sweep s "
        f"--out {tmp_path}\n")


def test_an_interrupt_outside_the_runs_keeps_them_and_says_how_to_resume(sweep, tmp_path, capsys):
    sweep(KeyboardInterrupt())
    assert command.cmd_sweep(parse("s", "--out", str(tmp_path / "o"), "--results", str(tmp_path / "r"))) == 130
    assert capsys.readouterr().err.endswith(
        f"interrupted outside the runs: every finished run is kept in {tmp_path / 'r'}; the same command skips them "
        f"and writes the summary: arm sweep s --out {tmp_path / 'o'} --results {tmp_path / 'r'}\n")


def test_an_interrupt_before_anything_is_chosen_is_just_130(monkeypatch, capsys):
    def interrupted(name):
        raise KeyboardInterrupt
    monkeypatch.setattr(command, "load_sweep", interrupted)
    assert command.cmd_sweep(parse("s", "--samples", "2")) == 130
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_or_sighup_outside_the_runs_is_an_interrupt_and_the_handlers_come_back(sig):
    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    with pytest.raises(KeyboardInterrupt):
        with command.TerminateAsInterrupt():
            signal.raise_signal(sig)
    assert {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)} == before
    seen = []
    thread = threading.Thread(target=lambda: seen.append(command.TerminateAsInterrupt().__enter__().old))
    thread.start()
    thread.join()
    assert seen == [{}]     # only the main thread takes signals


@pytest.mark.parametrize("flag", ["--jobs", "--samples"])
@pytest.mark.parametrize("value", ["0", "-2"])
def test_no_runs_at_a_time_is_refused_in_one_line_with_exit_2(flag, value, capsys):
    from arm_bringup.cli import main
    assert main(["sweep", "flex2-robustness", flag, value, "--out", "/nonexistent/never"]) == 2
    assert capsys.readouterr().err == (f"arm sweep: error: {flag} {value} is invalid: allowed an integer of at "
                                       "least 1\n")
    assert command.chosen_sets(parse("flex2-robustness", "--jobs", "1", "--samples", "1")) == {"samples": 1}
