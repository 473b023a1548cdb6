"""SIGINT to `arm run`, over the real processes: everything it started stops, the bag is closed with its
summary, one line says what was kept and how to go on (no nan figure, no report), no node log holds a
traceback, and the exit code is 130. A second SIGINT while stopping ends at once; and `arm analyze` of a
bag with no step says so in one line."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from stack_helpers import REPO, arm
from injector import wait_until

from test_fault_matrix import announced_step


def start(out, scenario, *sets):
    args = [sys.executable, "-m", "arm_bringup.cli", "run", scenario, "--no-plots", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID", "ARM_ROS_DOMAIN_ID")}
    return subprocess.Popen(args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def gone(pid: int) -> bool:
    try:
        return open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def assert_clean_interruption(proc, out, stdout, stderr, pids):
    """The interruption's checks; returns the one line `arm run` printed."""
    assert proc.returncode == 130, stderr
    assert all(gone(pid) for pid in pids.values())
    lines = [line for line in stderr.splitlines() if line.startswith("arm run:")]
    assert len(lines) == 1 and lines[0].startswith("arm run: interrupted: stopped during "), stderr
    assert "the same command starts the run again" in lines[0]
    assert "nan" not in (stdout + stderr).lower().replace("nanosec", "") and "Traceback" not in stderr
    assert stdout == ""            # no report of a run cut short
    logs = out / "run" / "logs"
    if not logs.exists():     # stopped before the recorder made the bag: the logs stay in the work folder
        logs = out.parent / f".{out.name}.run" / "logs"
    assert list(logs.glob("*.log"))
    for log in logs.glob("*.log"):
        assert "Traceback" not in log.read_text(errors="replace"), log.read_text(errors="replace")
    return lines[0]


def test_sigint_while_stepping_stops_everything_and_closes_the_bag_with_its_summary(bags):
    out = bags / "stepping"
    proc = start(out, "flex2-point", "duration=60", "controller=pd")
    work = bags / ".stepping.run"
    wait_until(lambda: (work / "pids.json").exists() and announced_step(work) > 50, timeout=300,
               what="the run to step")
    pids = json.loads((work / "pids.json").read_text())
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    line = assert_clean_interruption(proc, out, stdout, stderr, pids)
    assert "states recorded, the bag closed with its summary" in line and f"arm analyze {out}" in line
    # (every recording of a test is opened with rosbags, its counts checked, and it must not be truncated:
    # the conftest does that after the test)
    codes = json.loads((out / "run" / "resources.json").read_text())["exit_codes"]
    assert set(codes.values()) <= {0, 130}, codes


def test_sigint_during_start_up_stops_everything_without_a_traceback(bags):
    out = bags / "startup"
    proc = start(out, "flex1-step", "duration=0.2")
    work = bags / ".startup.run"
    wait_until(lambda: (work / "pids.json").exists(), timeout=300, what="the processes to start")
    pids = json.loads((work / "pids.json").read_text())
    time.sleep(1.0)            # the nodes are importing or building: the stop must be clean either way
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    line = assert_clean_interruption(proc, out, stdout, stderr, pids)
    assert "stopped during start-up" in line


@pytest.mark.allow_truncated      # the recorder is killed before it can close the bag: it is reindexed
def test_a_second_sigint_while_stopping_ends_at_once(bags):
    """With the sim, the controller and the recorder stopped (SIGSTOP), the first SIGINT's ordered stop would
    wait out three stop time-outs (3 × 10 s); a second SIGINT kills every process at once instead. The bound
    (20 s, the reindexing of the bag and the exit included) documents that it does not wait for them."""
    out = bags / "twice"
    proc = start(out, "flex1-step", "duration=60")
    work = bags / ".twice.run"
    wait_until(lambda: (work / "pids.json").exists() and announced_step(work) > 0, timeout=300,
               what="the run to step")
    pids = json.loads((work / "pids.json").read_text())
    for name in ("sim", "flex1_controller", "recorder"):
        os.kill(pids[name], signal.SIGSTOP)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.5)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert time.monotonic() - sent < 20.0, "the second SIGINT waited for the stop's time-outs"
    assert proc.returncode == 130, stderr
    assert all(gone(pid) for pid in pids.values())
    assert "Traceback" not in stderr
    codes = json.loads((out / "run" / "resources.json").read_text())["exit_codes"]
    assert codes["sim"] == codes["flex1_controller"] == codes["recorder"] == -9, codes


def test_analyze_of_a_bag_without_a_step_says_so_in_one_line(bags):
    """A run whose controller dies in start-up leaves a closed bag without a state: `arm run` and then
    `arm analyze` say that no step was recorded, in one line each."""
    out = bags / "nostep"
    proc = start(out, "flex1-step", "duration=0.2")
    work = bags / ".nostep.run"
    # Once the recorder has opened the bag, before step 0 (the sim waits for the controller's announcement).
    wait_until(lambda: (work / "pids.json").exists() and (out / "nostep_0.mcap").exists(), timeout=300,
               what="the recorder to open the bag")
    os.kill(json.loads((work / "pids.json").read_text())["flex1_controller"], signal.SIGKILL)
    assert announced_step(work) < 0, "step 0 went before the controller was killed"
    _, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 4 and "node 'flex1_controller' ended during start-up" in stderr, stderr
    assert "no step was recorded" in stderr
    assert (out / "metadata.yaml").exists(), "the recorder closed the bag it had opened"
    analysed = arm("analyze", str(out), "--no-plots", check=False)
    assert analysed.returncode == 2 and analysed.stdout == "", analysed.stderr
    assert analysed.stderr.strip().splitlines()[-1] == (f"arm analyze: error: {out}: no step was recorded "
                                                        "(no /joint_states in the recording)")
