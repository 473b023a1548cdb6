"""The recorder under stress, with the real processes: the disk filling up during a recording (a small tmpfs the
test mounts; skipped where mounting is not permitted), and the recorder stopped (SIGSTOP) in the middle of a run."""
import json
import os
import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest
import yaml

from arm_flex2.analysis import load_recording
from arm_common.errors import EXIT_RECORDING
from arm_common.scenarios import load
from arm_common.system import simulate
from stack_helpers import REPO, arm, validate_bag
from injector import wait_until


@pytest.mark.allow_truncated
@pytest.mark.parametrize("compose", ["false", "true"])   # the recorder in a process of its own, or with the sim
def test_a_full_disk_ends_the_run_with_exit_5_and_keeps_the_bag_readable_up_to_the_failure(small_disk, tmp_path,
                                                                                            count_streamed_messages,
                                                                                            compose):
    out = small_disk / "run"
    proc = arm("run", "flex2-point", "--no-plots", "--out", str(out), "--set", "controller=pd",
               "--set", "duration=20", "--set", f"compose={compose}", check=False)
    assert proc.returncode == EXIT_RECORDING, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    # The run stops at the failure, long before its 20 s, also when the recorder shares the sim's process.
    assert "recorder" in proc.stderr and "ended during stepping" in proc.stderr, proc.stderr
    logs = sorted((out / "run" / "logs").iterdir())
    if compose == "false":
        assert "No space left on device" in proc.stderr, proc.stderr
        log = (out / "run" / "logs" / "recorder.log").read_text()
    else:   # one container: its log holds the recorder's lines
        assert len(logs) == 1, logs
        log = logs[0].read_text()
    assert "recording stopped: No space left on device" in log and f"arm reindex {out}" in log

    # The file ends at its last complete chunk, and metadata.yaml counts exactly what it holds.
    mcap = out / "run_0.mcap"
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    held = count_streamed_messages(mcap)
    assert held == meta["message_count"] > 100
    # The run was ended, long before its 20 s: every state recorded is the twin's.
    rec = load_recording(out)
    assert rec.truncated and 0 < rec.t[-1] < 19.0
    twin = simulate("flex2", load("flex2-point").with_overrides({"controller": "pd",
                                                                 "duration": float(rec.t[-1])}).settings)
    assert np.array_equal(rec.x, twin.x[:len(rec.x)])
    # `arm analyze` reads it as it is (its report into a folder with room), and says it was cut short.
    report = json.loads(arm("analyze", str(out), "--json", "--no-plots", "--out", str(tmp_path / "a")).stdout)
    assert report["truncated"] and report["samples"] > 0

    # With room again, `arm reindex` makes it complete: rosbags reads every message the file held.
    room = tmp_path / "room" / "run"
    shutil.copytree(out, room)
    arm("reindex", str(room))
    validate_bag(room)
    assert yaml.safe_load((room / "metadata.yaml").read_text())["rosbag2_bagfile_information"][
        "message_count"] == held


def sim_step(work) -> int:
    try:
        hits = [line for line in (work / "logs" / "sim.log").read_text().splitlines() if line.startswith("progress")]
    except OSError:
        return 0
    return int(hits[-1].split()[1].split("/")[0]) if hits else 0


def test_a_stopped_recorder_does_not_hold_the_loop_and_the_gap_it_leaves_is_said(tmp_path):
    """The recorder SIGSTOPped for more steps than the writers keep (RUN_QOS_DEPTH = 1000 samples, KEEP_LAST),
    then resumed. The writers do not wait for it: the sim runs every step meanwhile. The samples older than the
    writers' history are lost to it; DDS reports the loss, the recorder logs it, stores it in the bag
    (`arm_recording_lost`) and exits 5 (so does the run), and `arm analyze` says the recording is incomplete. What it did
    record is the twin's, bit for bit, on both sides of the gap."""
    from arm_common.node_runtime import RUN_QOS_DEPTH
    out = tmp_path / "paused"
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--no-plots", "--out",
                             str(out), "--set", "controller=pd", "--set", "duration=6"], cwd=REPO, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"})
    work = tmp_path / ".paused.run"
    wait_until(lambda: (work / "pids.json").exists() and sim_step(work) > 500, timeout=300, what="the run to step")
    recorder = json.loads((work / "pids.json").read_text())["recorder"]
    os.kill(recorder, signal.SIGSTOP)
    stopped_at = sim_step(work)
    try:
        wait_until(lambda: sim_step(work) > stopped_at + 2 * RUN_QOS_DEPTH, timeout=300,
                   what="the loop to run on without the recorder")
    finally:
        os.kill(recorder, signal.SIGCONT)
    resumed_at = sim_step(work)
    _, stderr = proc.communicate(timeout=300)
    assert "Traceback" not in stderr
    assert "the sim completed every step" in stderr and "recorder" in stderr, stderr
    assert json.loads((out / "run" / "resources.json").read_text())["exit_codes"]["recorder"] == EXIT_RECORDING
    assert proc.returncode == EXIT_RECORDING   # only the recorder failed: a recording fault
    assert "the recording has a gap" in (out / "run" / "logs" / "recorder.log").read_text()

    rec = load_recording(out)
    assert rec.truncated and "the recorder lost" in rec.truncation_reason
    # Which topics lost samples is DDS's to say, and a count it reports is not always a hole: one stall lost
    # /clock only, the states still in the transport's buffers; another named /joint_states, yet every
    # state reached the bag (seen in CI; presumably samples already in the stopped reader's shared-memory
    # port when the writer gave up on them). So: any gap in the states lies inside the stall, and then DDS
    # named /joint_states.
    from arm_recording.bag_reader import read_bag
    from arm_recording.bag_writer import LOST_RECORD
    lost = {topic for record in read_bag(out, topics=[]).metadata_named(LOST_RECORD) for topic in record}
    assert lost
    steps = np.round(rec.t * 1000).astype(int)
    gaps = [(a, b) for a, b in zip(steps[:-1], steps[1:]) if b - a > 1]
    assert not gaps or "/joint_states" in lost, (gaps, lost)
    assert all(stopped_at - 100 <= a and b <= resumed_at + 100 for a, b in gaps), (gaps, stopped_at, resumed_at)
    assert steps[0] == 0 and steps[-1] == 6000          # the end is recorded again once it runs
    twin = simulate("flex2", load("flex2-point").with_overrides({"controller": "pd", "duration": 6}).settings)
    assert np.array_equal(rec.x, twin.x[steps])
    report = json.loads(arm("analyze", str(out), "--json", "--no-plots").stdout)
    assert report["truncated"] and "the recorder lost" in report["truncation_reason"]
