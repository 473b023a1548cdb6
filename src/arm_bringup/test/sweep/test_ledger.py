"""What became of a sweep's runs: counts, the reports kept for the study, the progress line and its ETA
(arm_bringup.sweep.ledger)."""
import pytest

from arm_bringup.sweep import ledger as ledger_module
from arm_bringup.sweep.ledger import Ledger, SweepResult, said, short_duration


@pytest.mark.parametrize("seconds, text", [(0, "0s"), (59.4, "59s"), (59.6, "1m00s"), (60, "1m00s"), (61, "1m01s"),
                                           (3599, "59m59s"), (3600, "1h00m"), (3661, "1h01m"), (7325, "2h02m")])
def test_a_duration_reads_as_seconds_minutes_or_hours(seconds, text):
    assert short_duration(seconds) == text


def test_each_outcome_is_said_in_a_word_and_a_failure_with_its_first_line():
    assert said({"status": "complete"}) == "ok"
    assert said({"status": "interrupted"}) == "interrupted"
    assert said({"status": "failed", "exit_code": 3, "problem": "exit 3: diverged\nmore"}) == \
        "diverged (exit 3) exit 3: diverged"
    assert said({"status": "failed", "exit_code": 4, "problem": "exit 4: " + "x" * 300}) == \
        "FAILED " + ("exit 4: " + "x" * 300)[:200]
    assert said({"status": "failed", "problem": ""}) == "FAILED "


def test_a_new_ledger_has_nothing_recorded_and_no_eta():
    ledger = Ledger(3)
    assert (ledger.entries, ledger.reports, ledger.ran) == ({}, {}, 0)
    assert ledger.line(0) == "[0/3 done, 0 failed, 0 running, ETA –]"


def test_a_run_recorded_counts_and_keeps_its_report_for_the_study():
    ledger = Ledger(4)
    ledger.record("a", {"name": "a", "status": "complete", "exit_code": 0, "report": {"errors": 1}})
    ledger.record("b", {"name": "b", "status": "failed", "exit_code": 3, "problem": "diverged", "report": {"e": 2}})
    ledger.record("c", {"name": "c", "status": "failed", "exit_code": None, "problem": "died", "report": None})
    ledger.record("d", {"name": "d", "status": "interrupted", "exit_code": 130, "report": {"partial": True}})
    assert ledger.reports == {"a": {"errors": 1}, "b": {"e": 2}}          # never an interrupted run's
    assert ledger.entries["a"] == {"name": "a", "status": "complete", "exit_code": 0}   # the report taken out
    assert ledger.ran == 3
    assert (ledger.count("complete"), ledger.count("failed"), ledger.count("interrupted")) == (1, 2, 1)
    assert ledger.failures() == {"b": "diverged", "c": "died"}


def test_a_skipped_run_keeps_its_report_and_mark_and_is_not_counted_as_run():
    ledger = Ledger(2)
    report = {"errors": 1, "sweep_run": {"name": "a", "status": "complete", "exit_code": 0}}
    ledger.skipped("a", report)
    assert ledger.reports == {"a": report} and ledger.ran == 0
    assert ledger.entries["a"] == {"name": "a", "status": "complete", "exit_code": 0, "skipped": True}


def test_an_interrupted_run_is_marked_with_its_identity_and_why():
    ledger = Ledger(1)
    ledger.interrupted("a", "h1", "not started: sweep interrupted")
    assert ledger.entries == {"a": {"name": "a", "status": "interrupted", "run_hash": "h1",
                                    "problem": "not started: sweep interrupted", "exit_code": None}}


def test_the_eta_is_the_pace_of_the_runs_that_ran_times_those_left(monkeypatch):
    clock = [100.0]
    monkeypatch.setattr(ledger_module.time, "monotonic", lambda: clock[0])
    ledger = Ledger(10, t0=100.0)
    ledger.skipped("s", {"sweep_run": {"status": "complete"}})
    ledger.record("a", {"status": "complete"})
    ledger.record("b", {"status": "failed", "problem": "x"})
    clock[0] = 130.0          # 2 runs in 30 s: 15 s each, 7 left
    assert ledger.line(2) == "[2/10 done, 1 failed, 2 running, ETA 1m45s]"


def test_the_pace_counts_from_when_the_ledger_was_opened():
    ledger = Ledger(1)
    ledger.record("a", {"status": "complete"})
    assert ledger.line(0) == "[1/1 done, 0 failed, 0 running, ETA 0s]"


def test_a_result_carries_the_summary_the_failures_and_the_ledger(tmp_path):
    ledger = Ledger(1)
    result = SweepResult(tmp_path / "summary.md", {"a": "x"}, True, ledger)
    assert (result.summary, result.failures, result.interrupted, result.ledger) == (
        tmp_path / "summary.md", {"a": "x"}, True, ledger)
