"""The fault matrix over the real processes: every node of every system × {start-up, stepping, shutdown} ×
{SIGKILL, SIGTERM, SIGSTOP}, each signal sent to the node's own process while `arm run` runs.

Each row must (`expected`; docs/fault-matrix.md is written from it): end within its bound, name the node, exit 4 (5 for
a killed recorder: a recording fault), and leave a bag that rosbags and mcap_ros2 read whose /joint_states
are every step up to the last one the sim had announced before the fault. The full matrix is `slow`; CI runs
flex1's every node × phase with SIGKILL, and SIGTERM and SIGSTOP on its controller (`CI_ROWS`).

Injection: start-up as soon as the processes exist (pids.json); stepping once the sim has announced a step
past 0; shutdown once the sim has printed its end of run, with `arm run` itself held (SIGSTOP) for the moment
of the injection, so that its own stop signal cannot come first.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from dataclasses import dataclass

import numpy as np
import pytest

from arm_bringup.process_watch import HANG_MARGIN_S, STOP_TIMEOUT_S
from arm_common import scenarios, system
from arm_sim.supervisor import END_OF_RUN

from stack_helpers import REPO, validate_bag

PHASES = ("start-up", "stepping", "shutdown")
SIGNALS = {"SIGKILL": signal.SIGKILL, "SIGTERM": signal.SIGTERM, "SIGSTOP": signal.SIGSTOP}
# Shorter time-outs than the defaults, so that a hung node is found sooner; the start's stays long enough for
# six Python processes to import and match on a loaded 2-core machine (measured: up to about 30 s).
TIMEOUTS = ("start_timeout_s=40", "answer_timeout_s=3", "watchdog_s=1")
START_TIMEOUT_S = 40.0
# The bound each row must end within, from the injection to `arm run`'s exit (its analysis of the bag
# included): generous, a guarantee, not a speed figure. A hung node costs its phase's time-out on top.
BASE_BOUND_S = 90.0
HANG_BOUND_S = {"start-up": START_TIMEOUT_S + HANG_MARGIN_S + STOP_TIMEOUT_S,
                "stepping": 10.0 + 2 * STOP_TIMEOUT_S,   # the sim's heartbeat; the hung node's and the recorder's stop
                "shutdown": 2 * STOP_TIMEOUT_S}
STEPPING_STEPS = 3000     # a stepping row's run length: seconds of wall time on this machine


def run_nodes(system_name: str) -> tuple[str, list[str], float, float]:
    """(scenario, the node names of its run with the recorder, Ts, the scenario's own duration) of a system's
    conformance scenario."""
    arm_system = system.get(system_name)
    scenario = arm_system.conformance.scenario
    base = scenarios.load(scenario)
    settings = base.with_overrides(dict(arm_system.conformance.settings)).settings
    nodes = system.resolve(system_name, settings)
    sim = next(n for n in nodes if n.name == "sim")
    return (scenario, ["recorder"] + [n.name for n in nodes], float(sim.params["Ts"]),
            float(base.settings["duration"]))


def all_rows():
    for name in sorted(system.names()):
        for node in run_nodes(name)[1]:
            for phase in PHASES:
                for sig in SIGNALS:
                    yield name, node, phase, sig


CI_ROWS = ([("flex1", node, phase, "SIGKILL") for node in run_nodes("flex1")[1] for phase in PHASES]
           + [("flex1", "flex1_controller", phase, sig) for phase in PHASES for sig in ("SIGTERM", "SIGSTOP")])


@dataclass(frozen=True)
class Outcome:
    """What a row must do (docs/fault-matrix.md is written from these)."""
    exit_codes: tuple[int, ...]    # `arm run`'s exit code, when the run fails as it should
    may_complete: bool             # a stop request, not a failure: the run may also complete (exit 0)
    bound_s: float                 # from the injection to `arm run`'s exit
    in_ci: bool


def expected(system_name: str, node: str, phase: str, sig: str) -> Outcome:
    """The outcome a row must have: the node named, its exit code, within its bound, and a gap-free bag.

    SIGTERM in shutdown is the very stop request the launcher sends each node, so the node may just stop as asked
    (which of the two came first is a race); the recorder closes on SIGTERM once nothing came for a moment, and a
    lockstep loop keeps it busy to the end, so a run whose recorder got it after start-up may complete with every
    step (else it ends 5, named)."""
    may_complete = sig == "SIGTERM" and (phase == "shutdown" or (node == "recorder" and phase != "start-up"))
    bound = BASE_BOUND_S + (HANG_BOUND_S[phase] if sig == "SIGSTOP" else 0.0)
    return Outcome((4, 5) if node == "recorder" else (4,), may_complete, bound,
                   (system_name, node, phase, sig) in CI_ROWS)


def sim_log_lines(work: Path) -> list[str]:
    try:
        return (work / "logs" / "sim.log").read_text(errors="replace").splitlines()
    except OSError:
        return []


def announced_step(work: Path) -> int:
    hits = [line for line in sim_log_lines(work) if line.startswith("progress ")]
    return int(hits[-1].split()[1].split("/")[0]) if hits else -1


def wait_for(condition, proc, what: str, timeout_s: float = 300.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if proc.poll() is not None:
            pytest.fail(f"arm run ended ({proc.returncode}) before {what}:\n{proc.communicate()[1]}")
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def inject(system_name: str, node: str, phase: str, sig: str, out: Path) -> dict:
    """One row: start the run, send the signal in the phase, wait for `arm run`. Returns what happened."""
    scenario, _, Ts, duration = run_nodes(system_name)
    # A stepping row's run is long enough to be hit while it steps, within the scenario's own length (rrr's
    # square path is 2 s at most).
    steps = min(STEPPING_STEPS, round(duration / Ts)) if phase == "stepping" else 200
    args = [sys.executable, "-m", "arm_bringup.cli", "run", scenario, "--no-plots", "--out", str(out),
            "--set", f"duration={steps * Ts:.6g}"]
    for setting in TIMEOUTS:
        args += ["--set", setting]
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID", "ARM_ROS_DOMAIN_ID")}
    proc = subprocess.Popen(args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    work = out.parent / f".{out.name}.run"
    wait_for(lambda: (work / "pids.json").exists(), proc, "the processes to start")
    pid = json.loads((work / "pids.json").read_text())[node]
    if phase == "stepping":
        wait_for(lambda: announced_step(work) > 0, proc, "the run to step")
    if phase == "shutdown":
        wait_for(lambda: any(line.startswith(END_OF_RUN) for line in sim_log_lines(work)), proc, "the run's end")
        proc.send_signal(signal.SIGSTOP)       # `arm run` holds still: its stop signal cannot come first
    before = announced_step(work)
    injected_at, injected_wall = time.monotonic(), time.time()
    try:
        os.kill(pid, SIGNALS[sig])
    except ProcessLookupError:
        pytest.fail(f"{node} had ended before the {phase} fault could be injected")
    finally:
        if phase == "shutdown":
            proc.send_signal(signal.SIGCONT)
    stdout, stderr = proc.communicate(timeout=600)
    ended_s = time.monotonic() - injected_at
    if sig == "SIGSTOP":   # a process we stopped that the run did not end is ours to end
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    noticed = json.loads((out / "run" / "supervision.json").read_text() if (out / "run").exists()
                         else (work / "supervision.json").read_text())
    return {"code": proc.returncode, "stdout": stdout, "stderr": stderr, "ended_s": ended_s, "before": before,
            "Ts": Ts, "detected_s": noticed["noticed_at"] - injected_wall,
            # when the sim's own verdict (a time-out, the watchdog) was read, if that came after the fault
            "verdict_s": (noticed["sim_end_read_at"] - injected_wall
                          if (noticed.get("sim_end_read_at") or 0) > injected_wall else None)}


def recorded_stamps(bag: Path) -> np.ndarray:
    """/joint_states stamps [ns] in the bag as mcap_ros2 decodes them (first copy of each, in order)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    with open(next(bag.glob("*.mcap")), "rb") as f:
        stamps = [msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec for *_, msg in
                  make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/joint_states"])]
    return np.unique(np.array(stamps, dtype=np.int64))


def check_row(system_name: str, node: str, phase: str, sig: str, out: Path) -> dict:
    want = expected(system_name, node, phase, sig)
    row = inject(system_name, node, phase, sig, out)
    stderr = row["stderr"]
    assert "Traceback" not in stderr and "Traceback" not in row["stdout"], stderr
    if want.may_complete and row["code"] == 0:   # a stop request, not a failure (`expected`)
        assert "run complete" in stderr, stderr
    else:
        assert row["code"] in want.exit_codes, stderr
        assert f"'{node}'" in stderr, f"{node} is not named:\n{stderr}"
    assert row["ended_s"] < want.bound_s, f"ended {row['ended_s']:.1f} s after the fault (bound {want.bound_s:g} s)"
    if (out / "metadata.yaml").exists():
        validate_bag(out)                              # rosbags reads it, its counts match metadata.yaml
        stamps = recorded_stamps(out)                  # mcap_ros2 reads it
        ts_ns = int(round(row["Ts"] * 1e9))
        assert np.array_equal(stamps, np.arange(len(stamps)) * ts_ns), "the recorded steps have a gap"
        if node != "recorder":    # every step the sim had announced before the fault is in the bag
            assert len(stamps) > row["before"], (len(stamps), row["before"])
        if len(stamps):   # `arm run` analysed what is there
            assert row["stdout"].strip(), stderr
        else:
            assert "no step was recorded" in stderr
    else:
        assert phase == "start-up" and "no step was recorded" in stderr, stderr
    return row


@pytest.mark.allow_truncated      # a killed recorder's original is kept beside the reindexed bag
@pytest.mark.parametrize("system_name,node,phase,sig", CI_ROWS, ids=lambda v: str(v))
def test_fault_matrix_ci_rows(bags, system_name, node, phase, sig):
    check_row(system_name, node, phase, sig, bags / "run")


@pytest.mark.slow
@pytest.mark.allow_truncated
@pytest.mark.parametrize("system_name,node,phase,sig", [r for r in all_rows() if r not in CI_ROWS],
                         ids=lambda v: str(v))
def test_fault_matrix_full(bags, system_name, node, phase, sig):
    check_row(system_name, node, phase, sig, bags / "run")
