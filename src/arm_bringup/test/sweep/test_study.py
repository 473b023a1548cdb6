"""A sweep from start to summary without a cluster: the study's runs, those complete already skipped, the runs in
the study's order, and summary.md and summary.json (arm_bringup.sweep.study). The runs on Dask are
tests/integration/test_dask_sweep.py's."""
import json

import pytest

from arm_analysis.study import SweepRun
from arm_bringup.sweep import study
from arm_bringup.sweep.identity import code_version, run_hash
from arm_bringup.sweep.ledger import Ledger
from arm_bringup.sweep.study import Placement, Sweep, in_study_order


class Study:
    """A study of three flex2 runs whose summary lists the reports it got, in the order it got them."""
    options = ()

    def __init__(self, takes=("sets", "progress"), fails=False):
        self.takes, self.fails, self.got = takes, fails, None

    def runs(self, sets):
        return [SweepRun(n, "flex2-point", {"controller": c, "duration": sets.get("duration", 0.1)})
                for n, c in (("pd", "pd"), ("pd_ff", "pd_ff"), ("pid_ff", "pid_ff"))]

    def cost(self, run):
        return {"pid_ff": 3.0, "pd_ff": 2.0, "pd": 1.0}[run.name]

    @property
    def summarize(self):
        def summarize(reports, failures, out_dir, sets=None, progress=None):
            if self.fails:
                raise KeyError("pd_ff")
            self.got = (list(reports), failures, out_dir, sets, progress)
            return "# compare\n" + ", ".join(reports)
        if self.takes == ():
            return lambda reports, failures, out_dir: self.got or "# bare"
        return summarize


@pytest.fixture
def registered(monkeypatch):
    chosen = Study()
    monkeypatch.setattr(study, "load_sweep", lambda name: chosen if name == "cmp" else study.load_sweep(name))
    return chosen


def finished(results, run, version, status="complete", exit_code=0):
    folder = results / run.name
    folder.mkdir(parents=True)
    report = {"errors": {"e1": 1.0}, "ratio": float("inf"),
              "sweep_run": {"name": run.name, "run_hash": run_hash(run, version), "status": status,
                            "exit_code": exit_code, "problem": "", "wall_s": 3.0}}
    (folder / "report.json").write_text(json.dumps(report))
    return report


def test_an_unknown_sweep_names_the_known_ones():
    with pytest.raises(ValueError, match="^unknown sweep 'nosuch'; known: .*flex2-thesis"):
        study.load_sweep("nosuch")
    assert hasattr(study.load_sweep("rpp-compare"), "runs")


def test_the_study_gets_the_reports_in_its_order_whatever_order_they_finished_in():
    runs = [SweepRun(n, "flex2-point") for n in ("a", "b", "c")]
    finished_reports = {"c": 3, "a": 1}
    assert list(in_study_order(runs, finished_reports).items()) == [("a", 1), ("c", 3)]


def test_a_sweep_opens_with_its_runs_their_identities_and_absolute_folders(registered, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sweep = study.open_sweep("cmp", "out", {"duration": 0.2}, print, "res")
    assert (sweep.out_dir, sweep.results) == (tmp_path / "out", tmp_path / "res")
    assert sweep.out_dir.is_dir() and sweep.results.is_dir()
    assert [r.name for r in sweep.runs] == ["pd", "pd_ff", "pid_ff"] and sweep.sets == {"duration": 0.2}
    assert sweep.hashes == {r.name: run_hash(r, sweep.version) for r in sweep.runs}
    assert sweep.version == code_version() and sweep.ledger.total == 3
    assert study.open_sweep("cmp", tmp_path / "o2", {}, print, None).results == tmp_path / "o2"


def test_the_runs_complete_already_are_skipped_and_the_rest_go_costliest_first(registered, tmp_path):
    lines = []
    sweep = study.open_sweep("cmp", tmp_path, {}, lines.append, None)
    report = finished(tmp_path, sweep.runs[1], sweep.version)
    assert [r.name for r in study.not_yet_complete(sweep)] == ["pid_ff", "pd"]
    assert sweep.ledger.reports == {"pd_ff": report} and sweep.ledger.entries["pd_ff"]["skipped"] is True
    assert lines == [f"1 of 3 runs already complete in {tmp_path} (same settings and code {sweep.version}): skipped"]
    lines.clear()
    fresh = study.open_sweep("cmp", tmp_path / "other", {}, lines.append, None)
    assert len(study.not_yet_complete(fresh)) == 3 and lines == []


def test_a_sweep_whose_runs_are_all_complete_writes_its_summary_without_a_cluster(registered, tmp_path):
    results, out = tmp_path / "results", tmp_path / "out"
    version = code_version()
    for run in registered.runs({}):
        finished(results, run, version)
    lines = []
    result = study.run_sweep("cmp", out, sets={}, progress=lines.append, results=results)
    assert result.interrupted is False and result.failures == {}
    assert lines[-1] == f"writing the summary of 3 reports to {out / 'summary.md'}..."
    text = (out / "summary.md").read_text()
    assert text == ("# compare\npd, pd_ff, pid_ff\n\n3 runs: 3 complete, 0 failed, 0 interrupted; 3 were "
                           "already done (skipped); as many as the cluster had threads at a time on nowhere "
                           f"(nothing to run), 0.0 s wall; code {version}; failed: none\n")
    assert (out / "pd").is_symlink() and (out / "pd").resolve() == (results / "pd").resolve()
    data = json.loads((out / "summary.json").read_text())
    assert (data["sweep"], data["code_version"], data["where"], data["jobs"], data["interrupted"]) == (
        "cmp", version, "nowhere (nothing to run)", None, False)
    assert data["counts"] == {"complete": 3, "failed": 0, "interrupted": 0, "skipped": 3}
    assert data["reports"]["pd"]["ratio"] is None      # strict JSON: a non-finite number is null
    assert data["runs"]["pd"]["path"] == str(results / "pd") and data["runs"]["pd"]["skipped"] is True
    assert registered.got[1:] == ({}, out, {}, lines.append)


def sweep_of(tmp_path, chosen, entries, reports):
    ledger = Ledger(3, entries=entries, reports=reports)
    runs = chosen.runs({})
    return Sweep("cmp", chosen, runs, {"k": 1}, tmp_path, tmp_path / "results", "v9", {r.name: "h" for r in runs},
                 ledger, print)


ENTRIES = {"pd": {"name": "pd", "status": "complete", "exit_code": 0, "report": {"stale": 1}},
           "pd_ff": {"name": "pd_ff", "status": "failed", "exit_code": 4, "problem": "exit 4: lqr_pid died"},
           "pid_ff": {"name": "pid_ff", "status": "interrupted", "exit_code": None, "problem": "not started"}}


def test_the_summary_says_every_outcome_where_the_runs_ran_and_which_were_interrupted(tmp_path):
    chosen = Study()
    sweep = sweep_of(tmp_path, chosen, dict(ENTRIES), {"pd": {"e": 1}})
    summary = study.write_summary(sweep, Placement(2, "an embedded Dask cluster (this machine)", 12.34, True))
    assert summary == tmp_path / "summary.md"
    assert summary.read_text() == (
        "# compare\npd\n\n3 runs: 1 complete, 1 failed, 1 interrupted; 0 were already done (skipped); 2 at a time on "
        "an embedded Dask cluster (this machine), 12.3 s wall; code v9; failed: pd_ff\n"
        "Interrupted (not in the tables): pid_ff\n")
    assert chosen.got[:4] == (["pd"], {"pd_ff": "exit 4: lqr_pid died"}, tmp_path, {"k": 1})
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data["runs"]["pd"] == {"scenario": "flex2-point", "overrides": {"controller": "pd", "duration": 0.1},
                                  "name": "pd", "status": "complete", "exit_code": 0,
                                  "path": str(tmp_path / "results" / "pd")}
    assert (data["jobs"], data["wall_s"], data["interrupted"], data["sets"]) == (2, 12.34, True, {"k": 1})
    assert data["counts"] == {"complete": 1, "failed": 1, "interrupted": 1, "skipped": 0}


def test_a_study_that_takes_neither_sets_nor_progress_is_called_without_them(tmp_path):
    sweep = sweep_of(tmp_path, Study(takes=()), dict(ENTRIES), {})
    assert study.study_text(sweep, {}, False) == "# bare"


def test_a_study_that_cannot_summarise_an_interrupted_sweep_says_so(tmp_path):
    sweep = sweep_of(tmp_path, Study(fails=True), dict(ENTRIES), {})
    assert study.study_text(sweep, {}, True) == ("# cmp\n\nThe study's tables need more than the runs that finished "
                                                 "(KeyError: 'pd_ff').")
    with pytest.raises(KeyError):
        study.study_text(sweep, {}, False)    # a sweep that was not interrupted: the study's failure is a bug


def test_runs_are_linked_beside_the_summary_once(tmp_path):
    (tmp_path / "results" / "a").mkdir(parents=True)
    (tmp_path / "out").mkdir()
    study.link_runs(tmp_path / "out", tmp_path / "results", ["a", "missing"])
    assert (tmp_path / "out" / "a").is_symlink() and not (tmp_path / "out" / "missing").exists()
    study.link_runs(tmp_path / "out", tmp_path / "results", ["a"])   # again: nothing to do
    assert (tmp_path / "out" / "a").resolve() == (tmp_path / "results" / "a").resolve()
