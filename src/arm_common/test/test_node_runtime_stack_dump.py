"""A node process that does not stop writes every thread's stack to its log when the launcher asks
(STACKS_SIGNAL, just before it kills it), even from inside a blocking C call, and goes on running."""
import signal
import subprocess
import sys
import time

from arm_common.errors import STACKS_SIGNAL

HUNG = """
import sys, time
from arm_common.node_runtime import dump_stacks_on_request
def stuck_in_shutdown():
    print("ready", flush=True)
    time.sleep(30)
dump_stacks_on_request()
stuck_in_shutdown()
"""


def test_the_stacks_signal_writes_every_threads_stack_and_the_process_lives_on():
    proc = subprocess.Popen([sys.executable, "-c", HUNG], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        proc.send_signal(STACKS_SIGNAL)
        time.sleep(0.5)
        assert proc.poll() is None            # a dump, not the signal's default action (termination)
    finally:
        proc.send_signal(signal.SIGKILL)
        _, stderr = proc.communicate(timeout=30)
    assert "Current thread" in stderr and "in stuck_in_shutdown" in stderr, stderr
