"""The fault matrix: each fault with the real processes; the report and /diagnostics name what happened."""
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest
import yaml

from arm_flex2.analysis import load_recording
from arm_common.system import simulate
from arm_common.scenarios import load

from stack_helpers import REPO, arm
from injector import Injector, wait_until


def start_run(out, *sets, env=None):
    args = [sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--no-plots", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    return subprocess.Popen(args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=None if env is None else {**os.environ, **env})


def sim_step(work):
    try:
        hits = [l for l in (work / "logs" / "sim.log").read_text().splitlines() if l.startswith("progress")]
    except OSError:
        return 0
    return int(hits[-1].split()[1].split("/")[0]) if hits else 0


def stop_lqr_pid_mid_run(out, *sets, after_steps):
    """A 60 s run whose lqr_pid stops answering (SIGSTOP: alive, silent) once the sim is past `after_steps`;
    the driver's watchdog must end it (exit 4) with the safe (zero) current applied and said on /diagnostics.
    (A controller that exits instead is the launcher's to notice at once: test_fault_matrix.py.)
    Returns (stderr, report, rec)."""
    proc = start_run(out, "duration=60", "controller=pd", *sets)
    work = out.parent / f".{out.name}.run"
    wait_until(lambda: (work / "pids.json").exists() and sim_step(work) > after_steps, what="the run to step")
    pid = json.loads((work / "pids.json").read_text())["lqr_pid"]
    os.kill(pid, signal.SIGSTOP)
    try:
        _, stderr = proc.communicate(timeout=120)
    finally:   # the launcher kills a process that does not stop; this is for a test that failed before
        if os.path.exists(f"/proc/{pid}"):
            os.kill(pid, signal.SIGKILL)
    assert proc.returncode == 4, stderr
    report = json.loads((out / "report.json").read_text())
    assert "lqr_pid stopped answering" in report["sim_message"]
    rec = load_recording(out)
    # The sim's last state reports the motor torque of the step it applied: the safe (zero) current.
    assert np.all(rec.motor_torque[-1] == 0.0)
    watchdog = [d for d in rec.diagnostics if d["name"] == "current_driver" and "watchdog" in d["message"]]
    assert watchdog and "lqr_pid" in watchdog[0]["message"]
    return stderr, report, rec


def test_controller_stopped_mid_run_watchdog_safe_current_and_clean_end(bags):
    stderr, report, rec = stop_lqr_pid_mid_run(bags / "kill", "watchdog_s=1.0", "command=zoh", "Ts=0.0001",
                                               after_steps=200)
    assert "node 'lqr_pid' is stopped (process state T: SIGSTOP)" in stderr, stderr
    assert len(rec.t) == report["steps"] + 1 and not rec.truncated


def test_controller_stopped_in_real_time_watchdog_latches_the_safe_current_and_ends_the_run(bags):
    # In real time the sim keeps ticking while lqr_pid is silent: new states must not restart the watchdog,
    # and the safe command must reach the sim in time for a tick (so that it applies it and ends the run).
    _, report, rec = stop_lqr_pid_mid_run(bags / "rtkill", "command=zoh", "gains=dlqr", "variant=physical",
                                          "feedforward=physical", "Ts=0.005", "clock=realtime", "watchdog_s=0.5",
                                          after_steps=100)
    assert report["steps"] < 0.5 * 60 / 0.005      # ended by the watchdog, long before the run's end
    assert rec.loop.held[-1] == 0                    # the safe command arrived in time for its tick


# flex2 pd with a sampled dlqr loop: the runs a test joins with its own participant, and their numpy twin.
SAMPLED_RUN = {"controller": "pd", "command": "zoh", "Ts": 0.001, "gains": "dlqr", "variant": "physical"}


def start_run_in(domain, out, *sets):
    """A SAMPLED_RUN in the given ROS_DOMAIN_ID (which the test joins)."""
    return start_run(out, *(f"{k}={v}" for k, v in SAMPLED_RUN.items()), *sets,
                     env={"ARM_ROS_DOMAIN_ID": str(domain)})


def sampled_twin(duration: float):
    return simulate("flex2", load("flex2-point").with_overrides({**SAMPLED_RUN, "duration": duration}).settings)


def once(ready, inject, after_ns=0):
    """An injector's on_clock: on the first /clock at or after `after_ns` with `ready()` (the intended readers
    have matched our writer), `inject(t_ns)` runs; `on_clock.sent` holds what it returned."""
    def on_clock(t_ns):
        if not on_clock.sent and t_ns >= after_ns and ready():
            on_clock.sent.append(inject(t_ns))
    on_clock.sent = []
    return on_clock


def run_injecting(domain, out, injector, on_clock, duration=4.0):
    """A SAMPLED_RUN with `on_clock` on every /clock tick of the run; the run must end with exit code 0.

    4 s (≥ 7 s of wall time at this machine's ~550 steps/s): time for the injector to match the run's
    nodes while the run goes on, however fast the loop has become."""
    injector.on_clock = on_clock
    try:
        proc = start_run_in(domain, out, f"duration={duration}")
        _, stderr = proc.communicate(timeout=300)
    finally:
        injector.close()
    assert proc.returncode == 0, stderr


def test_nan_and_out_of_range_commands_are_rejected_counted_and_never_reach_the_plant(bags, run_domain):
    """Bad feedback currents (3 NaN, 2 of 1e12 A) for five steps ahead of the run, sent once the driver
    listens: they arrive before the controller's own (first copy wins) and must each be rejected."""
    from arm_common import messages
    out = bags / "nan"
    injector = Injector(run_domain, ["/arm/current/feedback"])
    ahead = 100                                  # steps: far more than one hop's delivery time
    steps = 4000
    bad_values = [float("nan")] * 3 + [1e12] * 2

    def inject(t_ns):
        first = t_ns // 1_000_000 + ahead
        for i, value in enumerate(bad_values):
            injector.publish("/arm/current/feedback", messages.joint_state(
                (first + i) * 1_000_000, ["motor1", "motor2"], effort=[value] * 2))
        return first
    on_clock = once(lambda: injector.matched("/arm/current/feedback", "current_driver", "recorder"), inject)
    run_injecting(run_domain, out, injector, on_clock, duration=steps / 1000)
    sent = on_clock.sent
    assert sent and sent[0] + len(bad_values) < steps, f"injected at step {sent}: too late for a {steps}-step run"
    report = json.loads((out / "report.json").read_text())
    assert report["counts"]["rejected"] == len(bad_values)
    rec = load_recording(out)
    assert np.all(np.isfinite(rec.x)) and np.all(np.abs(rec.motor_torque) < 1e6)
    # The driver held its last accepted current over the rejected steps (on_reject=hold). The state at
    # step k+1 carries the current applied over step k.
    first = sent[0]
    held = rec.motor_torque[first]
    assert np.all(rec.motor_torque[first + 1:first + 1 + len(bad_values)] == held)
    assert np.any(rec.motor_torque[first + 1 + len(bad_values)] != held)


def test_sigint_to_the_launcher_stops_every_node_and_closes_the_bag(bags):
    out = bags / "sigint"
    proc = start_run(out, "duration=60", "controller=pd")
    work = bags / ".sigint.run"
    wait_until(lambda: (work / "pids.json").exists() and sim_step(work) > 100, what="the run to step")
    pids = json.loads((work / "pids.json").read_text())
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    assert proc.returncode == 130
    for pid in pids.values():
        assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z"
    assert (out / "metadata.yaml").exists()
    assert not load_recording(out).truncated      # closed with its summary (validated again by conftest)


def test_two_runs_at_once_do_not_cross_talk(bags):
    runs = [start_run(bags / f"twin{i}", "duration=0.3", f"controller={c}") for i, c in enumerate(("pd", "pid_ff"))]
    for p in runs:
        p.communicate(timeout=300)
        assert p.returncode == 0
    for i, c in enumerate(("pd", "pid_ff")):
        rec = load_recording(bags / f"twin{i}")
        twin = simulate("flex2", load("flex2-point").with_overrides({"controller": c, "duration": 0.3}).settings)
        assert np.array_equal(rec.x, twin.x)


@pytest.mark.allow_truncated
def test_recorder_killed_bag_readable_by_all_and_reported_truncated(bags):
    out = bags / "reckill"
    proc = start_run(out, "duration=4", "controller=pd")
    work = bags / ".reckill.run"
    wait_until(lambda: (work / "pids.json").exists() and sim_step(work) > 1000, what="the run to step")
    os.kill(json.loads((work / "pids.json").read_text())["recorder"], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 5 and "recorder failed (killed by SIGKILL); bag reindexed" in stderr, stderr
    assert "node 'recorder' ended during stepping" in stderr, stderr
    # The truncated original as killed: mcap_ros2's streaming reader reads it up to its last chunk.
    from mcap.stream_reader import StreamReader
    from mcap.exceptions import EndOfFile
    from mcap.records import Message
    n = 0
    with open(out / "reckill_0.mcap.truncated", "rb") as f:
        try:
            for record in StreamReader(f).records:
                n += isinstance(record, Message)
        except EndOfFile:
            pass
    # The reindexed bag holds exactly those complete chunks: rosbags reads all of it, its counts match
    # metadata.yaml, and arm analyze says truncated. (How far the recorder had got when killed depends on
    # its lag behind the loop, which is not part of the lockstep: only a lower bound is fixed.)
    from conftest import validate_bag
    validate_bag(out)
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == n > 100
    report = json.loads(arm("analyze", str(out), "--json", "--no-plots").stdout)
    assert report["truncated"] and "reindexed after" in report["truncation_reason"]
    assert 0 < report["samples"] < 4001
    # Decoded, not only counted: mcap_ros2 and rosbags read the same states, and so does our loader.
    from rosbags.highlevel import AnyReader
    from test_fault_matrix import recorded_stamps
    with AnyReader([out]) as reader:
        states = [reader.deserialize(raw, c.msgtype) for c, _, raw in
                  reader.messages(connections=[c for c in reader.connections if c.topic == "/joint_states"])]
    by_rosbags = np.unique([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in states])
    by_mcap_ros2 = recorded_stamps(out)
    ours = np.round(load_recording(out).t * 1e9).astype(np.int64)
    assert np.array_equal(by_rosbags, by_mcap_ros2) and np.array_equal(by_mcap_ros2, ours)
    assert all(len(m.position) == 4 and np.all(np.isfinite(m.position)) for m in states)


def test_late_and_duplicated_messages_are_ignored_by_stamp(bags, run_domain):
    """Once the run is past t = 50 ms, a late state and a late command for t = 20 ms arrive; the recording
    must equal the numpy twin, and the sim counts the stale command."""
    from arm_common import messages
    injector = Injector(run_domain, ["/joint_states", "/arm/motor_current"])

    def inject(t_ns):
        late = 20_000_000
        injector.publish("/joint_states", messages.joint_state(
            late, ["link1", "link2", "motor1", "motor2"], [9.0] * 4, [9.0] * 4, [0.0] * 4))
        injector.publish("/arm/motor_current", messages.joint_state(late, ["motor1", "motor2"], effort=[1e4, 1e4]))
        return t_ns
    on_clock = once(lambda: (injector.matched("/arm/motor_current", "sim", "recorder")
                             and injector.matched("/joint_states", "lqr_pid", "current_driver", "recorder")),
                    inject, after_ns=50_000_000)
    run_injecting(run_domain, bags / "late", injector, on_clock)
    assert on_clock.sent, "the injector never saw the run pass 50 ms"
    report = json.loads((bags / "late" / "report.json").read_text())
    assert report["counts"]["stale"] >= 1
    rec = load_recording(bags / "late")
    assert np.array_equal(rec.x, sampled_twin(4.0).x)


def test_malformed_bytes_are_dropped_counted_and_reported(bags, run_domain):
    """Bytes that are not the topic's CDR (a valid header, then a truncated body), sent to the driver and to
    the sim mid-run: each is dropped before any step sees it, counted per topic on /diagnostics, and the
    recording equals the numpy twin."""
    garbage = b"\x00\x01\x00\x00" + b"\x07" * 9
    injector = Injector(run_domain, ["/arm/current/feedback", "/arm/motor_current"])

    def inject(t_ns):
        injector.publish("/arm/current/feedback", garbage)
        injector.publish("/arm/motor_current", garbage)
        return t_ns
    on_clock = once(lambda: (injector.matched("/arm/current/feedback", "current_driver")
                             and injector.matched("/arm/motor_current", "sim")), inject, after_ns=50_000_000)
    run_injecting(run_domain, bags / "garbage", injector, on_clock)
    assert on_clock.sent, "the injector never saw the run pass 50 ms"
    rec = load_recording(bags / "garbage")
    last = {d["name"]: d["values"] for d in rec.diagnostics}
    assert last["current_driver"]["malformed /arm/current/feedback"] == "1"
    assert last["sim"]["malformed /arm/motor_current"] == "1"
    assert np.array_equal(rec.x, sampled_twin(4.0).x)
