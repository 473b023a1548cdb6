"""The composed layout's failure path over real DDS: a node that raises in its callback ends the container
(exit 4) with that node named, its neighbours stop, and the recorder closes the bag with every step before."""
import os
import subprocess
import sys

import numpy as np

from stack_helpers import REPO
from test_fault_matrix import recorded_stamps

RAISE_AT_STEP = 50


def test_an_exception_in_one_composed_nodes_callback_ends_the_run_naming_it(bags):
    out = bags / "raise"
    Ts_ns = 1_000_000                                      # flex1-step's Ts
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID", "ARM_ROS_DOMAIN_ID")}
    env.update(PYTHONPATH=os.pathsep.join([str(REPO / "tests" / "integration" / "raise_in_callback"),
                                           env.get("PYTHONPATH", "")]),
               ARM_TEST_RAISE_AT_NS=str(RAISE_AT_STEP * Ts_ns))
    proc = subprocess.run([sys.executable, "-m", "arm_bringup.cli", "run", "flex1-step", "--no-plots", "--out",
                           str(out), "--set", "layout=composed", "--set", "duration=0.2", "--set", "Ts=0.001"],
                          cwd=REPO, capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 4, proc.stderr
    assert "node 'flex1_controller' raised ZeroDivisionError in a callback" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    # Every state up to the one the controller failed on is in the bag (closed: the conftest checks it).
    assert np.array_equal(recorded_stamps(out), np.arange(RAISE_AT_STEP + 1) * Ts_ns)
