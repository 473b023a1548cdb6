"""A node's process from start to exit code (arm_common.node_runtime.run_node), each run a process of its own
on a leased ROS_DOMAIN_ID: the codes the launcher reads, on stdout, stderr and in ARM_EXIT_CODE_FILE."""
import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("rclpy")

NODE = """
import sys
from arm_common.node_runtime import LockstepNode, NodeStartError, run_node

class Finishing(LockstepNode):
    def __init__(self):
        super().__init__("finishing")
        if sys.argv[1] == "refuse":
            raise NodeStartError("finishing: parameter 'x' = 1 is invalid", exit_code=5)
        if sys.argv[1] == "finish":
            self.create_timer(0.01, self.finish)
        if sys.argv[1] == "fail":
            self.create_timer(0.01, lambda: 1 / 0)
        print("built", flush=True)

    def finish(self):
        self.exit_code, self.done = 3, True

    def close(self, ack_timeout_s=3.0):
        print("closed", flush=True)
        super().close(ack_timeout_s)

args = ["--ros-args", "--params-file", sys.argv[2]] if len(sys.argv) > 2 else None
code = run_node(Finishing, args)
print(f"returned {code}", flush=True)
"""


@pytest.fixture
def launch(tmp_path):
    from arm_bringup.launcher import DomainLease
    lease = DomainLease()
    started = []

    def start(*argv):
        env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   ARM_EXIT_CODE_FILE=str(tmp_path / "exit-code"), PYTHONPATH=os.pathsep.join(sys.path))
        started.append(subprocess.Popen([sys.executable, "-c", NODE, *argv], env=env, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True))
        return started[-1]
    yield start
    for proc in started:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    lease.release()


def finished(proc, timeout=60):
    out, err = proc.communicate(timeout=timeout)
    return out.splitlines(), err


def test_a_node_that_finishes_returns_its_exit_code_once_closed(launch, tmp_path):
    out, _ = finished(launch("finish"))
    assert out == ["built", "closed", "returned 3"] and (tmp_path / "exit-code").read_text() == "3\n"


def test_a_node_that_cannot_start_says_why_and_returns_its_code(launch, tmp_path):
    out, err = finished(launch("refuse"))
    assert out == ["returned 5"] and "error: finishing: parameter 'x' = 1 is invalid\n" in err
    assert (tmp_path / "exit-code").read_text() == "5\n"


def test_arguments_rclpy_refuses_are_bad_input(launch, tmp_path):
    broken = tmp_path / "params.yaml"
    broken.write_text("finishing: [unclosed\n")
    out, err = finished(launch("finish", str(broken)))
    assert out == ["returned 2"] and "error: cannot start: " in err
    assert not (tmp_path / "exit-code").exists()                 # nothing had started


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_closes_the_node_and_returns_its_stopped_code(launch, tmp_path, sig):
    proc = launch("spin")
    assert proc.stdout.readline() == "built\n"
    time.sleep(0.2)
    proc.send_signal(sig)
    out, _ = finished(proc)
    assert out == ["closed", "returned 0"] and (tmp_path / "exit-code").read_text() == "0\n"


def test_a_callback_that_raises_fails_the_process_after_closing_the_node(launch, tmp_path):
    out, err = finished(launch("fail"))
    assert out == ["built", "closed"] and "ZeroDivisionError" in err
    assert (tmp_path / "exit-code").read_text() == "1\n"
