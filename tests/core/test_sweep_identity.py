"""What identifies a sweep's run (its hash), what counts as done, the order the runs go out and reach the
study in, and the strict summary JSON (no cluster here)."""
import json
import math

import pytest

from arm_analysis.study import SweepRun
from arm_bringup import sweep
from arm_common import scenarios


@pytest.mark.parametrize("value", [1e-05, 0.1, 2.5e-4, 1e20, -3.0, math.inf, True, False, 7, "pd_ff", "3", "1.0",
                                   "true", "it's"])
def test_every_setting_reaches_arm_run_as_itself(value):
    text = sweep.set_text("k", value)
    assert scenarios.parse_value(text) == value and type(scenarios.parse_value(text)) is type(value)


def test_a_setting_that_would_not_survive_the_command_line_is_refused():
    with pytest.raises(ValueError, match="does not survive"):
        sweep.set_text("weights", (1.0, 2.0))   # a tuple reads back as the string "(1.0, 2.0)"


def test_the_hash_follows_the_resolved_settings_and_the_code():
    run = SweepRun("a", "flex2-point", {"controller": "pd", "duration": 0.3})
    same = SweepRun("other name", "flex2-point", {"duration": 0.3, "controller": "pd"})
    default = SweepRun("a", "flex2-point", {"controller": "pd", "duration": 0.3, "Ts": 0.001})   # the file's Ts
    assert sweep.run_hash(run, "v1") == sweep.run_hash(same, "v1") == sweep.run_hash(default, "v1")
    assert sweep.run_hash(run, "v1") != sweep.run_hash(run, "v2")
    assert sweep.run_hash(run, "v1") != sweep.run_hash(SweepRun("a", "flex2-point", {"controller": "pd_ff",
                                                                                     "duration": 0.3}), "v1")


def test_the_code_version_is_a_hash_of_the_installed_sources():
    version = sweep.code_version()
    assert version.startswith("src-") and version == sweep.code_version()


def _write(results, name, mark):
    (results / name).mkdir(parents=True)
    (results / name / "report.json").write_text(json.dumps({"errors": {}, "sweep_run": mark}))


def test_only_a_final_outcome_of_the_same_hash_counts_as_done(tmp_path):
    _write(tmp_path, "ok", {"run_hash": "h", "status": "complete", "exit_code": 0})
    _write(tmp_path, "diverged", {"run_hash": "h", "status": "failed", "exit_code": 3})
    _write(tmp_path, "silent", {"run_hash": "h", "status": "failed", "exit_code": 4})
    _write(tmp_path, "stopped", {"run_hash": "h", "status": "interrupted", "exit_code": 130})
    _write(tmp_path, "old", {"run_hash": "other", "status": "complete", "exit_code": 0})
    done = {n for n in ("ok", "diverged", "silent", "stopped", "old", "missing")
            if sweep.complete_report(tmp_path, n, "h") is not None}
    assert done == {"ok", "diverged"}


def test_a_flag_the_study_does_not_take_is_refused(capsys):
    from arm_bringup.cli import main
    assert main(["sweep", "rpp-compare", "--samples", "3", "--out", "/nonexistent/never"]) == 2
    assert "takes no --samples" in capsys.readouterr().err


def test_a_diverged_run_is_a_result_and_a_failed_run_fails_the_sweep():
    from arm_bringup.sweep import sweep_exit_code
    done = {"a": {"status": "complete", "exit_code": 0}, "b": {"status": "failed", "exit_code": 3}}
    assert sweep_exit_code(done) == 0
    assert sweep_exit_code({**done, "c": {"status": "failed", "exit_code": 4}}) == 4
    assert sweep_exit_code({**done, "d": {"status": "failed", "exit_code": None}}) == 4   # its worker kept dying


def test_the_costliest_runs_go_out_first_and_equal_costs_keep_the_studys_order():
    from arm_analysis.flex2.study import SWEEP as flex2_study
    runs = flex2_study.runs({"variants": "published", "redesign": "false"})
    order = [r.overrides["controller"] for r in sweep.submission_order(flex2_study, runs)]
    assert order == ["pid_ff"] * 5 + ["pd_ff"] * 5 + ["pd"] * 5
    ordered = sweep.submission_order(flex2_study, runs)
    assert [r.name for r in ordered if r.overrides["controller"] == "pd"] == \
        [r.name for r in runs if r.overrides["controller"] == "pd"]

    class NoEstimate:   # a study without cost(run): its own order
        pass
    assert sweep.submission_order(NoEstimate(), runs) == runs


def test_the_study_gets_the_reports_in_its_order_whatever_order_they_finished_in():
    runs = [SweepRun(n, "flex2-point") for n in ("a", "b", "c")]
    finished = {"c": 3, "a": 1}
    assert list(sweep.in_study_order(runs, finished).items()) == [("a", 1), ("c", 3)]
