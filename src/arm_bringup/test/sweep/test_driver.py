"""The Dask side of a sweep: the order the runs go out in, the submission loop over a real in-process cluster and
over stand-ins for its signal paths, the signals it counts, and the checks of the cluster it is given
(arm_bringup.sweep.driver)."""
import signal
import threading
import time

import pytest

from arm_analysis.study import SweepRun
from arm_bringup.sweep import driver
from arm_bringup.sweep.driver import Driver, Submission, SweepInterrupt, submission_order
from arm_bringup.sweep.ledger import Ledger

RUNS = [SweepRun(n, "flex2-point", {"controller": n}) for n in ("a", "b", "c")]
SUBMISSION = Submission("/results", {r.name: f"h-{r.name}" for r in RUNS}, "v1", False, "stop-1")


def test_the_costliest_runs_go_out_first_and_equal_costs_keep_the_studys_order():
    from arm_flex2.studies.thesis import SWEEP as flex2_study
    runs = flex2_study.runs({"variants": "published", "redesign": "false"})
    order = [r.overrides["controller"] for r in submission_order(flex2_study, runs)]
    assert order == ["pid_ff"] * 5 + ["pd_ff"] * 5 + ["pd"] * 5
    ordered = submission_order(flex2_study, runs)
    assert [r.name for r in ordered if r.overrides["controller"] == "pd"] == \
        [r.name for r in runs if r.overrides["controller"] == "pd"]

    class NoEstimate:   # a study without cost(run): its own order
        pass
    assert submission_order(NoEstimate(), runs) == runs


def fake_execute_run(run, results, run_hash_, version, plots, stop_name):
    """What a worker returns for a run, without running it: b fails, the others complete."""
    time.sleep(0.05)
    if run.name == "b":
        raise RuntimeError("its worker kept dying")
    return {"name": run.name, "status": "complete", "run_hash": run_hash_, "exit_code": 0, "problem": "",
            "report": {"run": run.name, "results": results, "version": version, "plots": plots, "stop": stop_name},
            "wall_s": 1.25, "host": "here", "worker": "w0"}


def test_every_run_goes_to_a_real_cluster_and_its_end_reaches_the_ledger(monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr(driver, "execute_run", fake_execute_run)
    monkeypatch.setattr(driver, "RETRIES", 0)
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None)
    client = distributed.Client(cluster)
    lines = []
    ledger = Ledger(3)
    try:
        interrupted = Driver(client, SUBMISSION, 2, ledger, lines.append, SweepInterrupt(), None).run(RUNS)
    finally:
        client.close()
        cluster.close()
    assert interrupted is False
    assert ledger.reports == {n: {"run": n, "results": "/results", "version": "v1", "plots": False, "stop": "stop-1"}
                              for n in ("a", "c")}
    assert ledger.entries["b"] == {"name": "b", "status": "failed", "run_hash": "h-b", "exit_code": None,
                                   "problem": "RuntimeError: its worker kept dying", "wall_s": 0.0}
    assert any(line.endswith("a: ok (1.2 s on here, worker w0)") for line in lines)
    assert any(line.endswith("b: FAILED RuntimeError: its worker kept dying (0.0 s)") for line in lines)
    assert len(lines) == 3 and lines[-1].startswith("[2/3 done, 1 failed, 0 running, ETA ")


class Future:
    def __init__(self, result=None, done=True):
        self._result, self._done = result, done

    def done(self):
        return self._done

    def result(self):
        return self._result


class Client:
    """Submissions become futures that are done at once (or never, with `hang`); what was asked is noted."""

    def __init__(self, hang=False, threads=None):
        self.hang, self.submitted, self.cancelled, self.threads = hang, [], [], threads or {"w0": 2}

    def submit(self, fn, run, *args, key, retries, pure):
        assert fn is driver.execute_run and key.startswith(f"arm-run-{run.name}-") and retries == 2 and not pure
        self.submitted.append((run.name, args))
        return Future({"name": run.name, "status": "complete", "exit_code": 0, "report": None}, done=not self.hang)

    def cancel(self, futures):
        self.cancelled += futures

    def nthreads(self):
        return self.threads


class Stop:
    def __init__(self):
        self.was_set = False

    def set(self):
        self.was_set = True


class Signals:
    def __init__(self, count=0):
        self.count = count


@pytest.fixture
def no_wait(monkeypatch):
    waits = []
    monkeypatch.setattr(driver, "wait_for_one", lambda pending, timeout_s: waits.append(timeout_s))
    return waits


def test_runs_go_out_in_order_with_what_their_worker_needs(no_wait):
    client = Client()
    Driver(client, SUBMISSION, 1, Ledger(3), lambda line: None, Signals(), Stop()).run(RUNS)
    assert client.submitted == [(n, ("/results", f"h-{n}", "v1", False, "stop-1")) for n in ("a", "b", "c")]


def test_without_jobs_the_cluster_threads_are_the_limit(no_wait):
    client = Client(hang=True, threads={"w0": 2, "w1": 1})
    d = Driver(client, SUBMISSION, None, Ledger(3), lambda line: None, Signals(), Stop())
    d.queue = list(RUNS)
    d.refresh_limit()
    assert d.limit == 3
    client.threads = {}
    d.refresh_limit()
    assert d.limit == 3        # read again only after 5 s
    d.limit_at -= 6.0
    d.refresh_limit()
    assert d.limit == 1        # at least one at a time
    assert Driver(client, SUBMISSION, 2, Ledger(3), None, Signals(), Stop()).limit == 2


def test_a_signal_stops_the_runs_out_and_a_second_gives_up_waiting_for_them(monkeypatch):
    client, stop, sigint, lines = Client(hang=True), Stop(), Signals(), []
    ledger = Ledger(3)
    d = Driver(client, SUBMISSION, 2, ledger, lines.append, sigint, stop)
    script = iter([lambda: None, lambda: setattr(sigint, "count", 1), lambda: setattr(sigint, "count", 2)])
    monkeypatch.setattr(driver, "wait_for_one", lambda pending, timeout_s: next(script)())
    assert d.run(RUNS) is True
    assert stop.was_set and len(client.cancelled) == 2 and d.pending == {}
    assert [name for name, _ in client.submitted] == ["a", "b"]    # c never went out
    assert lines == ["interrupted: stopping 2 running runs (signal again: do not wait for them)"]
    assert ledger.entries == {n: {"name": n, "status": "interrupted", "run_hash": f"h-{n}",
                                  "problem": "interrupted: not waited for", "exit_code": None} for n in ("a", "b")}


def test_after_the_grace_the_runs_out_are_not_waited_for(no_wait, monkeypatch):
    client, stop, sigint = Client(hang=True), Stop(), Signals(1)
    d = Driver(client, SUBMISSION, 1, Ledger(3), lambda line: None, sigint, stop)
    d.queue, d.pending = [], {Future(done=False): RUNS[0]}
    d.on_signal()
    assert not d.gave_up()
    d.interrupted_at -= driver.STOP_GRACE_S - 1.0
    assert not d.gave_up()
    d.interrupted_at -= 2.0
    assert d.gave_up() and client.cancelled


def test_a_finished_run_sends_the_next_one_out_before_its_line(no_wait):
    client, lines = Client(hang=True), []
    d = Driver(client, SUBMISSION, 1, Ledger(2), lines.append, Signals(), Stop())
    d.queue = [RUNS[1]]
    done = Future({"name": "a", "status": "failed", "exit_code": 3, "problem": "diverged at 1 s", "wall_s": 2.0})
    d.pending = {done: RUNS[0]}
    d.finished(done)
    assert [name for name, _ in client.submitted] == ["b"]
    assert lines == ["[0/2 done, 1 failed, 1 running, ETA 0s] a: diverged (exit 3) diverged at 1 s (2.0 s)"]


def test_the_sweeps_signals_are_counted_and_the_old_handlers_come_back(monkeypatch):
    from arm_bringup.sweep import driver
    left = []
    monkeypatch.setattr(driver, "leave_terminal", lambda: left.append(True))
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGHUP)
    with SweepInterrupt() as sigint:
        signal.raise_signal(signal.SIGTERM)
        signal.raise_signal(signal.SIGINT)
        signal.raise_signal(signal.SIGHUP)   # the sweep's terminal closed: its output leaves it
        assert sigint.count == 3 and left == [True]
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGHUP)) == before
    outside = []
    thread = threading.Thread(target=lambda: outside.append(SweepInterrupt().__enter__().old))
    thread.start()
    thread.join()
    assert outside == [{}]    # a thread cannot take the signals: the main thread keeps its handlers


class Workers:
    def __init__(self, versions):
        self.versions = versions

    def run(self, fn):
        assert fn is driver.code_version
        return self.versions


def test_every_worker_must_run_this_code():
    driver.check_workers(Workers({"tcp://a": "v1", "tcp://b": "v1"}), "v1")
    with pytest.raises(ValueError) as other:
        driver.check_workers(Workers({"tcp://a": "v1", "tcp://b": "v0"}), "v1")
    assert str(other.value) == ("workers run other code than this sweep (tcp://b: v0; here v1): install the same "
                                "tree on them")


class Dashboard:
    def __init__(self, port, bokeh=True, fails=False):
        self.port, self.bokeh, self.fails, self.dashboard_link = port, bokeh, fails, "http://host:1/status"

    def scheduler_info(self):
        if self.fails:
            raise OSError("gone")
        return {"services": {"dashboard": self.port} if self.port else {}}

    def run_on_scheduler(self, fn):
        assert fn() in (True, False)   # the check itself runs there: whether that machine has bokeh
        return self.bokeh


def test_the_dashboard_is_linked_only_where_there_is_one():
    assert driver.dashboard_link(Dashboard(8787), embedded=True) == "http://127.0.0.1:8787/status"
    assert driver.dashboard_link(Dashboard(8787), embedded=False) == "http://host:1/status"
    assert driver.dashboard_link(Dashboard(None), embedded=True) == ""
    assert driver.dashboard_link(Dashboard(8787, bokeh=False), embedded=True) == ""
    assert driver.dashboard_link(Dashboard(8787, fails=True), embedded=True) == ""


def test_waiting_for_one_returns_at_the_first_end_or_the_time_out():
    distributed = pytest.importorskip("distributed")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        quick, slow = client.submit(time.sleep, 0.05, pure=False), client.submit(time.sleep, 5, pure=False)
        t0 = time.monotonic()
        driver.wait_for_one({quick: 1, slow: 2}, 3.0)
        assert quick.done() and not slow.done() and time.monotonic() - t0 < 3.0
        t0 = time.monotonic()
        driver.wait_for_one({slow: 2}, 0.2)
        assert 0.15 < time.monotonic() - t0 < 3.0 and not slow.done()
        client.cancel([slow])


def test_a_worker_without_the_install_is_told_to_load_the_environment():
    err = ModuleNotFoundError("No module named 'arm_bringup'", name="arm_bringup")
    assert driver.task_problem(err) == ('the worker cannot import arm_bringup: start it in the project\'s '
                                        'environment (eval "$(./arm env)" in its shell, then dask worker ...)')
    assert driver.task_problem(ModuleNotFoundError("No module named 'yaml'", name="yaml")) == \
        "ModuleNotFoundError: No module named 'yaml'"
    assert driver.task_problem(OSError("disk full")) == "OSError: disk full"
