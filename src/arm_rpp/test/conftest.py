"""Test support of arm_rpp's tests: a recording's reading made from the offline twin, the parameters as
docs/parameters.md publishes them (tests/support/published_parameters), and a harness that runs a node
in-process over DDS (tests/support/node_harness)."""
import math

import numpy as np
import pytest
from node_harness import ros  # noqa: F401  (a fixture)
from published_parameters import published  # noqa: F401  (a fixture)


def recording(controller="pid_parallel", duration=3.0, dt=1e-3, design=None):
    """A recording as load_recording returns it, from the offline twin (u's last row NaN: after the run)."""
    from arm_rpp.controller import RppController
    from arm_rpp.experiment import simulate_step
    from arm_rpp.model import JOINT_NAMES
    from arm_rpp.report import RppRecording
    ys, us = [], []
    for joint in JOINT_NAMES:
        t, y, u = simulate_step(joint, controller, duration, dt)
        ys.append(y)
        us.append(np.append(u[:-1], np.nan))
    if design is None:
        design = {**RppController(controller).design(), "command": "zoh"}
    return RppRecording(t, np.column_stack(ys), np.full((len(t), 3), 10.0), np.column_stack(us),
                        {"scenario": "rpp-step", "settings": {"controller": controller, "step": 10.0},
                         "window": [0.0, math.inf]}, design, [], False, "")



@pytest.fixture
def twin_recording():
    """recording(controller, duration, dt, design): the offline twin's run as `arm_rpp.report` reads one."""
    return recording
