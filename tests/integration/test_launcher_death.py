"""`arm run` killed (SIGKILL) or its terminal closed (SIGHUP), in every layout, at start-up and while stepping:
no process of the run is left `BOUND_S` after the signal, and the bag opens with rosbags (the conftest checks
every bag) holding every step the sim had announced before it.

The run's processes are found by ancestry and by the launcher named in their environment (ARM_LAUNCHER_PID),
never by name, with `arm run` held (SIGSTOP) while they are listed and signalled. `warm` is `arm run` forked
from the run server as a sweep starts it, its containers forks of it (arm_bringup.container_fork).
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from launcher_death_helpers import descendants, kill_launcher, named_by, wait_gone
from stack_helpers import REPO, recorded_joint_states

# A process's clean stop after the launcher's death, or its own end GRACE_S (4 s) after it, and the reaping.
BOUND_S = 5.0
# A closed terminal is a stop signal, not a death: the ordered stop of SIGINT (the recorder drains, the bag's summary
# is written), bounded by the stop's own time-outs rather than by a death's grace.
ORDERED_STOP_S = 20.0
SCENARIO = ("flex1-step", "--set", "duration=30")   # 30 000 steps: the run is still stepping when it is killed
TS_NS = 1_000_000
LAYOUTS = ("distributed", "composed", "containers", "warm")
PHASES = ("start-up", "stepping")
SIGNALS = ("SIGKILL", "SIGHUP")
ROWS = [(layout, phase, sig) for layout in LAYOUTS for phase in PHASES for sig in SIGNALS]
# Each layout and each phase at least once, each signal at least twice; the others run with -m slow. A SIGHUP
# is the launcher's own ordered stop (the same in every layout), a SIGKILL each process's own end.
# A real terminal closing under a stepping run is a test of its own (below).
CI_ROWS = [("distributed", "stepping", "SIGKILL"), ("distributed", "start-up", "SIGHUP"),
           ("composed", "start-up", "SIGKILL"), ("warm", "stepping", "SIGKILL"), ("warm", "start-up", "SIGKILL")]


def expected_exit(sig: str) -> int:
    """`arm run`'s exit code: killed by the signal, or interrupted (130) by a SIGHUP as by SIGINT or SIGTERM."""
    return -signal.SIGKILL if sig == "SIGKILL" else 130


def announced_step(work: Path) -> int:
    """The last step the sim announced (`progress k/n`), in whichever process's log the sim writes; -1 before."""
    steps = [-1]
    for log in (work / "logs").glob("*.log"):
        steps += [int(line.split()[1].split("/")[0]) for line in log.read_text(errors="replace").splitlines()
                  if line.startswith("progress ")]
    return max(steps)


def start(out: Path, layout: str):
    """`arm run` into `out`: (its pid, a function that waits for its exit code)."""
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID", "ARM_ROS_DOMAIN_ID")}
    argv = ["run", *SCENARIO, "--no-plots", "--out", str(out),
            "--set", f"layout={'containers' if layout == 'warm' else layout}"]
    if layout == "warm":
        from arm_bringup import run_server
        process = run_server.start(argv[1:], out.parent / "arm_run.log", env)

        def exit_code():
            process.join(60)
            return process.exitcode
        return process.pid, exit_code
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", *argv], cwd=REPO, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return proc.pid, lambda: proc.wait(60)


def wait_for(condition, what: str, timeout_s: float = 300.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def started(work: Path) -> dict | None:
    """The run's pids.json once the launcher has written it whole (every process started), else None."""
    try:
        return json.loads((work / "pids.json").read_text())
    except (OSError, ValueError):
        return None


def assert_forked(work: Path) -> None:
    """The warm run's container of several nodes is a fork of it, not a new interpreter (its log's first line
    says so); a process of one node starts as `ros2 run` would start it."""
    from arm_bringup.container_fork import FORKED
    logs = [work / "logs" / f"{name}.log" for name in started(work)]
    wait_for(lambda: all(log.exists() and "\n" in log.read_text(errors="replace") for log in logs),
             "the containers' first lines")
    firsts = [log.read_text(errors="replace").partition("\n")[0] for log in logs]
    assert any(line.startswith(FORKED) for line in firsts), firsts


def assert_steps_kept(out: Path, announced: int) -> None:
    """The bag holds /joint_states gap-free from step 0 to at least the step announced before the signal (or
    the recorder had not opened it yet, at start-up)."""
    if announced < 0 and not (out / "metadata.yaml").exists():
        assert not list(out.glob("*.mcap")), "the bag was opened and left unclosed"
        return
    stamps = recorded_joint_states(out).stamps_ns
    assert len(stamps) >= announced + 1
    assert np.array_equal(stamps, np.arange(len(stamps)) * TS_NS)


@pytest.mark.parametrize("layout,phase,sig", CI_ROWS)
def test_no_process_of_a_run_outlives_its_launcher(layout, phase, sig, bags):
    check_launcher_death(layout, phase, sig, bags)


@pytest.mark.slow
@pytest.mark.parametrize("layout,phase,sig", [row for row in ROWS if row not in CI_ROWS])
def test_no_process_of_a_run_outlives_its_launcher_every_row(layout, phase, sig, bags):
    check_launcher_death(layout, phase, sig, bags)


def check_launcher_death(layout: str, phase: str, sig: str, bags: Path) -> None:
    """`sig` to `arm run` alone in `phase`; then every check of the module's docstring."""
    out = bags / "run"
    launcher, exit_code = start(out, layout)
    work = bags / ".run.run"
    try:
        if phase == "start-up":
            wait_for(lambda: started(work), "the run's processes")
        else:
            wait_for(lambda: announced_step(work) > 0, "the run to step")
        announced = announced_step(work)
        if layout == "warm":
            assert_forked(work)
    except BaseException:
        os.kill(launcher, signal.SIGTERM)   # a test that failed here leaves no run behind
        raise
    run, sent = kill_launcher(launcher, getattr(signal, sig))
    took = wait_gone(run, sent, BOUND_S + 30.0)
    print(f"launcher death: {layout} {phase} {sig}: {len(run)} processes, the last gone {took:.2f} s after "
          "the signal")
    assert run, "no process of the run was found"
    assert took <= BOUND_S, f"a process of the run was still alive {BOUND_S} s after {sig}"
    assert exit_code() == expected_exit(sig)
    assert_steps_kept(out, announced)


def test_a_node_started_by_hand_ends_after_the_grace_once_the_sim_has_ended_the_run(free_domain):
    """No launcher (as `ros2 run` starts it): the reference ends, exit 0, GRACE_S after the sim's final
    /diagnostics status, and not before."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from arm_bringup.launcher import find_executable
    from arm_common.node_runtime import STATUS_QOS
    from arm_common.run_end import GRACE_S
    from test_node_runtime import wait_for_node
    env = {k: v for k, v in os.environ.items() if k != "ARM_LAUNCHER_PID"}
    env.update(ROS_DOMAIN_ID=str(free_domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.Popen([str(find_executable("arm_control", "reference"))], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    context = rclpy.context.Context()
    try:
        wait_for_node("reference", free_domain)
        rclpy.init(context=context, domain_id=free_domain)
        sim = rclpy.create_node("sim", context=context)
        statuses = sim.create_publisher(DiagnosticArray, "/diagnostics", STATUS_QOS)
        progress = DiagnosticStatus(name="sim", values=[KeyValue(key="steps", value="10")])
        statuses.publish(DiagnosticArray(status=[progress]))
        time.sleep(1.0)
        final = DiagnosticStatus(name="sim", values=[KeyValue(key="exit_code", value="0")])
        statuses.publish(DiagnosticArray(status=[final]))
        published = time.monotonic()
        code = proc.wait(timeout=GRACE_S + 30.0)
        took = time.monotonic() - published
    finally:
        if proc.poll() is None:
            proc.kill()
        rclpy.try_shutdown(context=context)
    print(f"launcher death: a node started by hand ended {took:.2f} s after the sim's final status")
    assert code == 0
    assert GRACE_S - 0.5 <= took <= GRACE_S + 5.0


def test_closing_the_terminal_of_a_stepping_run_stops_it_in_order(bags):
    """`arm run` in a terminal of its own (a pseudo-terminal, as a shell's job): closing it sends the kernel's
    SIGHUP and makes every later write to it fail; the run still stops in order, exit 130, its bag closed."""
    import fcntl
    import select
    import termios
    out, work = bags / "run", bags / ".run.run"
    master, terminal = os.openpty()
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID", "ARM_ROS_DOMAIN_ID")}
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "run", *SCENARIO, "--no-plots", "--out",
                             str(out)], cwd=REPO, env=env, stdin=terminal, stdout=terminal, stderr=terminal,
                            start_new_session=True, preexec_fn=lambda: fcntl.ioctl(0, termios.TIOCSCTTY, 0))
    os.close(terminal)
    deadline = time.monotonic() + 300.0
    while announced_step(work) <= 0:      # what it writes is read, so that it never waits on a full terminal
        assert time.monotonic() < deadline and proc.poll() is None, "the run never stepped"
        if select.select([master], [], [], 0.05)[0]:
            os.read(master, 65536)
    announced = announced_step(work)
    run = descendants(proc.pid) | named_by(proc.pid)
    sent = time.monotonic()
    os.close(master)
    took = wait_gone(run, sent, ORDERED_STOP_S + 30.0)
    print(f"launcher death: the terminal closed while stepping: the last of {len(run)} processes gone "
          f"{took:.2f} s after")
    assert proc.wait(60) == 130
    assert took <= ORDERED_STOP_S
    assert (out / "run" / "resources.json").exists()   # the ordered stop ran to its end
    assert_steps_kept(out, announced)
