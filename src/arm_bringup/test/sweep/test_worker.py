"""One sweep run on a worker, with a stand-in for the forked `arm run` (no ROS, no cluster): its arguments and
environment, the stop it passes on, how its end becomes a mark, and its attempt folder moved into the results
(arm_bringup.sweep.worker)."""
import json
import os
import signal
import types

import pytest

from arm_analysis.study import SweepRun
from arm_bringup.sweep import worker
from arm_bringup.sweep.identity import complete_report

RUN = SweepRun("pd-fast", "flex2-point", {"controller": "pd", "Ts": 1e-05, "redesign": False})


def test_the_run_is_arm_run_of_its_scenario_with_every_override():
    assert worker.run_argv(RUN, "/r/bag", plots=True) == [
        "flex2-point", "--out", "/r/bag", "--set", "controller=pd", "--set", "Ts=1.0e-05", "--set", "redesign=false"]
    assert worker.run_argv(SweepRun("a", "rrr-1a"), "/b", plots=False) == ["rrr-1a", "--out", "/b", "--no-plots"]


def test_a_run_leases_its_own_domain_and_dies_with_this_process(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "5")
    monkeypatch.setenv("ARM_ROS_DOMAIN_ID", "6")
    monkeypatch.setenv("ARM_TEST_MARK", "kept")
    env = worker.child_environment()
    assert "ROS_DOMAIN_ID" not in env and "ARM_ROS_DOMAIN_ID" not in env and env["ARM_TEST_MARK"] == "kept"
    assert env["ARM_SWEEP_PARENT"] == str(os.getpid())
    monkeypatch.delenv("ROS_DOMAIN_ID")
    monkeypatch.delenv("ARM_ROS_DOMAIN_ID")
    assert "ROS_DOMAIN_ID" not in worker.child_environment()


def test_why_a_run_failed_is_what_arm_run_told_its_user(tmp_path):
    log = tmp_path / "arm_run.log"
    log.write_text("running flex2-point -> bag\nprogress: step 10/100\nstack: node 'lqr_pid' ended during stepping: "
                   "exit code 1; the last lines of its log x:\n  | ZeroDivisionError\n  | raised\n\n"
                   "analysing the recording\n")
    assert worker.failure_reason(log) == ("stack: node 'lqr_pid' ended during stepping: exit code 1; the last lines "
                                          "of its log x: | ZeroDivisionError | raised")
    log.write_text("error: setting 'Ts' = -1 is invalid\n# report\n")
    assert worker.failure_reason(log) == "error: setting 'Ts' = -1 is invalid"
    log.write_text("arm run: internal error: KeyError\nrecording and report: bag\n")
    assert worker.failure_reason(log) == "arm run: internal error: KeyError"
    log.write_text("a\nb\nc\nd\ne\nf\ng\n")   # no line of arm's: the last five
    assert worker.failure_reason(log) == "c\nd\ne\nf\ng"
    assert worker.failure_reason(log, n=3) == "f\ng"
    log.write_text("stack: " + "x" * 900 + "\n")
    assert len(worker.failure_reason(log)) == 800
    assert worker.failure_reason(tmp_path / "missing.log") == ""


def test_a_finished_attempt_replaces_an_older_folder_but_not_a_twin_that_finished_first(tmp_path):
    results = tmp_path / "results"
    attempt = results / ".attempts" / "a-1" / "a"
    attempt.mkdir(parents=True)
    (attempt / "mine").write_text("")
    (results / "a").mkdir()
    (results / "a" / "old").write_text("")
    assert worker.place_attempt(attempt, results / "a", "h") == results / "a"
    assert sorted(p.name for p in (results / "a").iterdir()) == ["mine"] and not attempt.exists()
    twin = results / ".attempts" / "a-2" / "a"
    twin.mkdir(parents=True)
    (results / "a" / "report.json").write_text(json.dumps({"sweep_run": {"run_hash": "h", "status": "complete",
                                                                          "exit_code": 0}}))
    assert worker.place_attempt(twin, results / "a", "h") == results / "a"
    assert twin.exists() and (results / "a" / "mine").exists()
    fresh = results / ".attempts" / "b-1" / "b"
    fresh.mkdir(parents=True)
    assert worker.place_attempt(fresh, results / "b", "h") == results / "b" and (results / "b").is_dir()


@pytest.mark.parametrize("code, interrupted, report, status, problem", [
    (0, False, {"e": 1}, "complete", ""),
    (3, False, {"e": 1}, "failed", "exit 3: error: diverged"),
    (0, False, None, "failed", "exit 0 but no report.json: error: diverged"),
    (130, True, None, "interrupted", "interrupted (exit 130)"),
    (0, True, {"e": 1}, "interrupted", "interrupted (exit 0)")])
def test_a_runs_end_is_complete_only_with_exit_0_and_a_report(tmp_path, code, interrupted, report, status, problem):
    log = tmp_path / "arm_run.log"
    log.write_text("error: diverged\n")
    assert worker.outcome(code, interrupted, report, log) == (status, problem)


class Proc:
    """The forked run: it ends after `runs_for` joins with `code`, or on SIGINT with 130."""

    def __init__(self, code, runs_for=1, on_end=None):
        self.pid, self.code, self.left, self.exitcode, self.on_end = 4242, code, runs_for, None, on_end
        self.joins = []

    def join(self, timeout):
        self.joins.append(timeout)
        self.left -= 1
        if self.left <= 0 and self.exitcode is None:
            self.exitcode = self.code
            if self.on_end:
                self.on_end()


class Stop:
    def __init__(self, set_after=None):
        self.calls, self.set_after = 0, set_after

    def is_set(self):
        self.calls += 1
        return self.set_after is not None and self.calls > self.set_after


def test_the_wait_is_on_the_process_and_a_stop_is_passed_on_once_as_sigint(monkeypatch):
    killed = []
    monkeypatch.setattr(os, "kill", lambda pid, sig: killed.append((pid, sig)))
    assert worker.wait_for_run(Proc(0, runs_for=3), Stop()) == (0, False)
    proc = Proc(130, runs_for=4)
    assert worker.wait_for_run(proc, Stop(set_after=1)) == (130, True)
    assert killed == [(4242, signal.SIGINT)] and proc.joins == [0.5] * 4


@pytest.fixture
def cluster(monkeypatch):
    """The worker's view of the cluster: its name and the sweep's stop event (set or not)."""
    import distributed
    state = {"set": False, "names": []}

    class Event:
        def __init__(self, name):
            state["names"].append(name)

        def is_set(self):
            return state["set"]
    monkeypatch.setattr(distributed, "Event", Event)
    monkeypatch.setattr(distributed, "get_worker", lambda: types.SimpleNamespace(name="w7"))
    return state


def fake_arm_run(code=0, report=True):
    """run_server.start's stand-in: `arm run` that writes its log line and, with `report`, a bag and its report."""
    started = []

    def start(argv, log, env):
        started.append((argv, env))
        bag = argv[argv.index("--out") + 1]

        def end():
            log.write_text("recording and report: done\n" if code == 0 else f"error: exit {code}\n")
            if report:
                os.makedirs(bag)
                with open(os.path.join(bag, "report.json"), "w") as f:
                    json.dump({"errors": {"e1": 0.5}}, f)
        return Proc(code, on_end=end)
    return start, started


def test_a_run_goes_through_an_attempt_into_its_folder_with_its_mark(tmp_path, monkeypatch, cluster):
    start, started = fake_arm_run()
    monkeypatch.setattr(worker.run_server, "start", start)
    result = worker.execute_run(RUN, str(tmp_path), "h1", "v1", True, "stop-9")
    assert cluster["names"] == ["stop-9"]
    (argv, env), = started
    assert argv[:2] == ["flex2-point", "--out"] and argv[2].startswith(str(tmp_path / ".attempts" / "pd-fast-"))
    assert env["ARM_SWEEP_PARENT"] == str(os.getpid())
    assert result["report"] == {"errors": {"e1": 0.5}, "sweep_run": {k: v for k, v in result.items() if k != "report"}}
    assert {k: result[k] for k in ("name", "run_hash", "code_version", "worker", "status", "exit_code", "problem")} == {
        "name": "pd-fast", "run_hash": "h1", "code_version": "v1", "worker": "w7", "status": "complete",
        "exit_code": 0, "problem": ""}
    assert result["ended_at"] >= result["started_at"] and result["wall_s"] == result["ended_at"] - result["started_at"]
    folder = tmp_path / "pd-fast"
    assert sorted(p.name for p in folder.iterdir()) == ["arm_run.log", "report.json", "sweep_run.json"]
    assert json.loads((folder / "sweep_run.json").read_text()) == result["report"]["sweep_run"]
    assert complete_report(tmp_path, "pd-fast", "h1") == result["report"]
    assert list((tmp_path / ".attempts").iterdir()) == [] and result["attempt"].startswith("pd-fast-")


def test_a_run_that_made_no_bag_still_leaves_its_log_and_mark(tmp_path, monkeypatch, cluster):
    start, _ = fake_arm_run(code=2, report=False)
    monkeypatch.setattr(worker.run_server, "start", start)
    result = worker.execute_run(RUN, str(tmp_path), "h1", "v1", False, "stop-9")
    assert (result["status"], result["exit_code"], result["problem"], result["report"]) == (
        "failed", 2, "exit 2: error: exit 2", None)
    assert sorted(p.name for p in (tmp_path / "pd-fast").iterdir()) == ["arm_run.log", "sweep_run.json"]


def test_a_run_interrupted_by_its_own_signal_is_marked_so(tmp_path, monkeypatch, cluster):
    start, _ = fake_arm_run(code=130, report=False)
    monkeypatch.setattr(worker.run_server, "start", start)
    result = worker.execute_run(RUN, str(tmp_path), "h1", "v1", True, "stop-9")
    assert (result["status"], result["problem"]) == ("interrupted", "interrupted (exit 130)")


def test_a_run_of_a_sweep_already_stopped_never_starts(tmp_path, monkeypatch, cluster):
    cluster["set"] = True
    monkeypatch.setattr(worker.run_server, "start", lambda *a: pytest.fail("started"))
    result = worker.execute_run(RUN, str(tmp_path), "h1", "v1", True, "stop-9")
    assert {k: v for k, v in result.items() if k != "host"} == {
        "name": "pd-fast", "run_hash": "h1", "code_version": "v1", "worker": "w7", "status": "interrupted",
        "exit_code": None, "problem": "not started: sweep interrupted", "report": None, "wall_s": 0.0}
    assert not (tmp_path / ".attempts").exists()
