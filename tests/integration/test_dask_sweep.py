"""Sweeps on Dask: a real `dask scheduler` and two `dask worker` processes on 127.0.0.1, a worker killed mid-sweep,
results equal to the embedded cluster's, and a sweep that is interrupted and then resumed."""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from arm_common import strict_json, system
from launcher_death_helpers import descendants, named_by, wait_gone
from stack_helpers import REPO, arm, recorded_joint_states, twin_joint_states, validate_bag

# Three short composed runs: the nominal plant and two drawn ones, under the nominal pd.
STUDY = ("flex2-robustness", "--samples", "2", "--seed", "7", "--set", "controllers=pd", "--set", "duration=0.3",
         "--no-plots")
RUNS = ("nominal_pd", "s001_pd", "s002_pd")
SAME = ("errors", "currents", "whole_run", "steps", "samples", "settings")
DASK = str(Path(sys.executable).parent / "dask")
# A killed worker's `arm run` gets SIGTERM from the kernel and stops its nodes in order (about a second), each
# process of the run ending by itself at most 4 s after the launcher's death should that stop hang.
KILLED_WORKER_BOUND_S = 10.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_until(predicate, what: str, proc=None, timeout=300.0):
    """Wait on a state this test cannot be told about (another process's files): polled, generous; fails at
    once, with its output, if `proc` ends first."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"ended (exit {proc.returncode}) before {what}:\n{proc.communicate()}")
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(scheduler address, client): the scheduler and two workers, each a process of ours, on loopback only."""
    from distributed import Client
    logs = tmp_path_factory.mktemp("dask")
    address = f"tcp://127.0.0.1:{_free_port()}"
    local = ["--dashboard-address", "127.0.0.1:0", "--no-dashboard"]
    procs = []

    def start(name, *args):
        log = open(logs / f"{name}.log", "wb")
        procs.append(subprocess.Popen([DASK, *args], stdout=log, stderr=subprocess.STDOUT, cwd=logs,
                                      start_new_session=True))
    start("scheduler", "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1], *local)
    for name in ("wA", "wB"):
        start(name, "worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--name", name,
              "--local-directory", str(logs / name), *local)
    client = Client(address, timeout="60s")
    try:
        client.wait_for_workers(2, timeout=120)
        yield address, client
    finally:
        client.close()
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.fixture(scope="module")
def embedded(tmp_path_factory):
    """The same runs through the embedded cluster (the default)."""
    out = tmp_path_factory.mktemp("embedded")
    proc = arm("sweep", *STUDY, "--out", str(out))
    return out, proc


def _report(results: Path, name: str) -> dict:
    return json.loads((results / name / "report.json").read_text())


def _attempt_started(results: Path, name: str | None = None):
    """An attempt whose nodes are up: (attempt folder, pids.json)."""
    for pids in sorted((results / ".attempts").glob("*/.*.run/pids.json")):
        if name is None or pids.parent.name == f".{name}.run":
            return pids.parents[1], json.loads(pids.read_text())
    return None


def _parent(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_a_cluster_sweep_survives_a_killed_worker_and_equals_the_embedded_one(cluster, embedded, tmp_path):
    address, client = cluster
    results, out = tmp_path / "results", tmp_path / "summary"
    sweep = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "sweep", *STUDY, "--scheduler", address,
                              "--results", str(results), "--out", str(out)], cwd=REPO, text=True,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    # Mid-run: once a run's nodes are up, kill the worker whose thread started its `arm run` (its nanny restarts it).
    attempt, pids = _wait_until(lambda: _attempt_started(results), "a run's nodes", sweep)
    killed = attempt.name.rsplit("-", 1)[0]
    killed_domain = json.loads((attempt / f".{killed}.run" / "run_info.json").read_text())["ros_domain_id"]
    node = next(iter(pids.values()))
    arm_run = _parent(node)
    worker = _parent(arm_run)
    assert worker in client.run(os.getpid).values()
    os.kill(worker, signal.SIGSTOP)   # held while the run's processes are listed: the list cannot change
    run = {arm_run} | descendants(arm_run) | named_by(arm_run)
    sent = time.monotonic()
    os.kill(worker, signal.SIGKILL)
    # The killed run's `arm run` died with its worker and stopped its nodes in order, all within the bound.
    took = wait_gone(run, sent, KILLED_WORKER_BOUND_S + 60.0)
    all_gone_at = time.time()
    print(f"killed worker: {len(run)} processes of its run, the last gone {took:.2f} s after the SIGKILL")
    assert took <= KILLED_WORKER_BOUND_S, "a process of the killed worker's run outlived the bound"
    stdout, stderr = sweep.communicate(timeout=600)
    assert sweep.returncode == 0, stderr
    # Dask ran the run again elsewhere, in a domain of its own, or in the same one once nothing was left on it.
    retry = json.loads((results / killed / "sweep_run.json").read_text())
    assert retry["attempt"] != attempt.name
    retry_domain = json.loads((results / killed / "run" / "run_info.json").read_text())["ros_domain_id"]
    assert retry_domain != killed_domain or retry["started_at"] >= all_gone_at - 0.1
    assert "3/3 done, 0 failed" in stderr and "on the cluster at " + address in stderr
    assert not (results / ".attempts").exists() and (out / "summary.md").exists() and (out / "nominal_pd").is_symlink()

    # Each run leased a ROS_DOMAIN_ID that no run overlapping it in time held (conftest validates every bag).
    spans = []
    for name in RUNS:
        mark = json.loads((results / name / "sweep_run.json").read_text())
        domain = json.loads((results / name / "run" / "run_info.json").read_text())["ros_domain_id"]
        spans.append((mark["started_at"], mark["ended_at"], domain))
    for i, (a0, a1, da) in enumerate(spans):
        for b0, b1, db in spans[i + 1:]:
            assert da != db or a1 <= b0 or b1 <= a0

    # Identical to the embedded cluster's runs: reports and recorded states, bit for bit, and to the twin.
    embedded_out, _ = embedded
    for name in RUNS:
        ours, theirs = _report(results, name), _report(embedded_out, name)
        assert {k: ours[k] for k in SAME} == {k: theirs[k] for k in SAME}, name
        a, b = recorded_joint_states(results / name), recorded_joint_states(embedded_out / name)
        assert np.array_equal(a.stamps_ns, b.stamps_ns) and np.array_equal(a.position, b.position)
        assert np.array_equal(a.velocity, b.velocity) and np.array_equal(a.effort, b.effort)
    settings = strict_json.loads((results / "s001_pd" / "run" / "run_info.json").read_text())["settings"]
    assert settings["plant.k_s"] != 450.0
    _, stamps, position, velocity = twin_joint_states("flex2", system.resolve("flex2", settings))
    drawn = recorded_joint_states(results / "s001_pd")
    assert np.array_equal(drawn.stamps_ns, stamps)
    assert np.array_equal(drawn.position, position) and np.array_equal(drawn.velocity, velocity)
    summary = json.loads((out / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    assert summary["counts"] == {"complete": 3, "failed": 0, "interrupted": 0, "skipped": 0}


def _interrupt_the_resumed_run(embedded_out: Path, tmp_path: Path, sig: int) -> tuple[Path, int, str]:
    """A copy of the finished sweep without s002_pd, resumed, and `sig` sent once s002_pd's nodes have started:
    (the copy, the sweep's exit code, its stderr)."""
    out = tmp_path / "sweep"
    shutil.copytree(embedded_out, out, symlinks=True)
    shutil.rmtree(out / "s002_pd")
    sweep = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "sweep", *STUDY, "--out", str(out)],
                             cwd=REPO, text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _wait_until(lambda: _attempt_started(out, "s002_pd"), "s002_pd's nodes", sweep)
    sweep.send_signal(sig)
    _, stderr = sweep.communicate(timeout=300)
    return out, sweep.returncode, stderr


def test_an_interrupted_sweep_keeps_what_finished_and_resumes(embedded, tmp_path):
    embedded_out, proc = embedded
    assert "3/3 done, 0 failed" in proc.stderr
    out, code, stderr = _interrupt_the_resumed_run(embedded_out, tmp_path, signal.SIGINT)
    assert code == 130, stderr
    assert "2 of 3 runs already complete" in stderr and "skipped" in stderr
    assert f"kept 2 of 3 finished runs in {out}" in stderr and "resume with: arm sweep flex2-robustness" in stderr
    # The interrupted run is kept and marked, and no table counts it.
    assert json.loads((out / "s002_pd" / "sweep_run.json").read_text())["status"] == "interrupted"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"]["s002_pd"]["status"] == "interrupted" and "s002_pd" not in summary["reports"]
    assert [r["run"] for r in json.loads((out / "robustness.json").read_text())["pd"]["runs"]] == ["s001_pd"]
    assert "Interrupted (not in the tables): s002_pd" in (out / "summary.md").read_text()

    resumed = arm("sweep", *STUDY, "--out", str(out))
    assert "2 of 3 runs already complete" in resumed.stderr and "s002_pd: ok" in resumed.stderr
    assert "nominal_pd: ok" not in resumed.stderr
    first, again = _report(embedded_out, "s002_pd"), _report(out, "s002_pd")
    assert {k: first[k] for k in SAME} == {k: again[k] for k in SAME}
    assert json.loads((out / "summary.json").read_text())["counts"] == {
        "complete": 3, "failed": 0, "interrupted": 0, "skipped": 2}
    assert (json.loads((out / "robustness.json").read_text())
            == json.loads((embedded_out / "robustness.json").read_text()))


def test_sigterm_stops_a_sweep_as_sigint_does_and_closes_the_interrupted_recording(embedded, tmp_path):
    embedded_out, _ = embedded
    out, code, stderr = _interrupt_the_resumed_run(embedded_out, tmp_path, signal.SIGTERM)
    assert code == 130, stderr
    assert "Traceback" not in stderr and "interrupted: stopping 1 running runs" in stderr
    assert f"kept 2 of 3 finished runs in {out}" in stderr and "resume with: arm sweep flex2-robustness" in stderr
    assert json.loads((out / "s002_pd" / "sweep_run.json").read_text())["status"] == "interrupted"
    assert "Interrupted (not in the tables): s002_pd" in (out / "summary.md").read_text()
    assert json.loads((out / "summary.json").read_text())["interrupted"] is True
    if any((out / "s002_pd").glob("*.mcap")):   # stopped after its recorder started: closed, with its summary
        from arm_analysis import load
        validate_bag(out / "s002_pd")
        assert not load(out / "s002_pd").truncated
