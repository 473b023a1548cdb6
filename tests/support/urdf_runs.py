"""Runs of an arm from a URDF for the tests of its report: a synthetic one set by hand (`synthetic`, on a
`FakeRecording`), and the urdf system's twin of a run written to an MCAP bag as the stack records it
(`write_twin_bag`)."""
from __future__ import annotations

import math

import numpy as np

from arm_common import system
from arm_common.cdr import encode_joint_state, encode_trajectory
from arm_urdf.analysis import UrdfRun
from known_bags import open_bag, write_run

SETTINGS = {"urdf": "flex1", "reference": "point", "q0": [0.0], "set_point": [0.8], "move_start": 0.0,
            "move_time": 0.3, "Ts": 0.001, "duration": 0.6}
TOPICS = {"/joint_states": "sensor_msgs/msg/JointState", "/arm/reference": "trajectory_msgs/msg/JointTrajectory",
          "/arm/motor_current": "sensor_msgs/msg/JointState", "/arm/controller_design": "std_msgs/msg/String"}


class FakeRecording:
    """What `analyse` reads of a recording, set by hand."""
    path = "bags/run"
    scenario, system, settings = "urdf-hold", None, {"Ts": 0.1, "duration": 0.4}
    truncated, truncation_reason = False, ""

    def __init__(self, window=None, design=None, sim=None, driver=None, limit=None):
        self.window, self.design = window, design
        self._status = {"sim": sim or {}, "current_driver": driver or {}}
        self._node = {"sim": {"urdf": "my.urdf"}, "current_driver": {} if limit is None else {"current_limit": limit}}

    def status(self, name):
        return self._status[name]

    def node(self, name):
        return self._node[name]

    def status_message(self, name):
        return f"{name} ended"


def synthetic(rec=None) -> UrdfRun:
    """Two links and an elastic motor's rotor (m2) over five steps of 0.1 s; no reference at t = 0.2 for l1, and
    the last held current NaN (after the run)."""
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    position = np.array([[0.0, 1.0, 1.0], [0.1, 1.2, 1.1], [0.3, 1.1, 1.4], [0.2, 0.9, 0.8], [0.25, 1.0, 1.0]])
    reference = np.array([[0.0, 1.0, 1.0], [0.2, 1.0, 1.0], [np.nan, 1.0, 1.0], [0.25, 1.0, 1.0],
                          [0.25, 1.0, 1.0]])
    current = np.array([[1.0, -2.0], [3.0, 0.5], [-4.0, 0.5], [2.0, -1.0], [np.nan, np.nan]])
    return UrdfRun(t, position, reference, current, ("l1", "l2", "m2"), ("m1", "m2"), 2,
                          rec or FakeRecording())


def write_twin_bag(bag_dir, settings: dict = SETTINGS, window=(0.0, math.inf)):
    """The urdf twin of a run of `settings` written as the stack records it, with the scenario's `window` (None:
    none); returns the twin's run."""
    arm = system.get("urdf")
    nodes = arm.resolve(settings)
    run = arm.load("twin")(nodes)
    cfg = {n.name: n.params for n in nodes}
    plant = arm.make_plant(cfg["sim"])
    from arm_urdf.control import feedback
    _, design = feedback(cfg["lqr_pid"])
    writer = open_bag(bag_dir, TOPICS)
    write_run(writer, "urdf-point", "urdf", settings, cfg, design, window)
    for k, x in enumerate(run.x):
        t_ns, log = int(round(run.t[k] * 1e9)), 10 + 3 * k
        position, velocity, effort = plant.measure(x, run.current[k - 1] if k else np.zeros(1))
        writer.write("/joint_states", encode_joint_state(t_ns, plant.joint_names, position, velocity, effort), log, log)
        x_ref = run.extra["x_ref"][k]
        writer.write("/arm/reference", encode_trajectory(t_ns, plant.joint_names, x_ref[0::2], x_ref[1::2]), log + 1,
                     log + 1)
        if k < len(run.current):
            writer.write("/arm/motor_current", encode_joint_state(t_ns, plant.motor_names, effort=run.current[k]),
                         log + 2, log + 2)
    writer.close()
    return run
