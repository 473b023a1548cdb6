"""What arm_control's node tests share: a toy arm that is not flex2 (one joint `q`, one motor `m`) with a
design of its own, and in-process rclpy (a context of its own on a leased ROS_DOMAIN_ID, loopback only) with a
probe node that drives the node under test with real messages and keeps what it publishes."""
from dataclasses import dataclass

import numpy as np
import pytest
from node_probe import Probe, probe_for, ros_context  # noqa: F401  (fixtures: tests/support)

from arm_common import system
from arm_common.parameters import Param, control_period
from arm_control.control_design import ControlDesign
from arm_control.lqr_pid import LqrPid


def toy_feedback(cfg):
    """u = k (r − q) + kd (ṙ − q̇) + ki ∫(r − q); a negative k is refused, as a design without a gain."""
    if cfg["k"] < 0:
        raise ValueError(f"k = {cfg['k']} destabilises the toy arm")
    ki = [[cfg["ki"]]] if cfg["ki"] else None
    return LqrPid([[cfg["k"], cfg["kd"]]], ki, integrated=[0]), {"K": [[cfg["k"], cfg["kd"]]], "ki": cfg["ki"]}


def toy_feedback_change(running, proposed):
    if proposed["kd"] != running["kd"]:
        raise ValueError("kd is fixed once the run starts")


# The reference is a ramp q̃ = speed·t; the feedforward holds bias·q̃.
TOY_DESIGN = ControlDesign(
    reference_parameters=(control_period(), Param("speed", "float", 1.0, "the ramp's speed", "rad/s", live=True)),
    feedback_parameters=(control_period(), Param("command", "str", "zoh", "zoh or policy", choices=("zoh", "policy")),
                         Param("k", "float", 2.0, "position gain", "A/rad", live=True),
                         Param("kd", "float", 0.5, "velocity gain", "A·s/rad", live=True),
                         Param("ki", "float", 0.0, "integral gain", "A/(rad·s)")),
    feedforward_parameters=(Param("bias", "float", 0.5, "current per rad of reference", "A/rad"),),
    names=lambda cfg: (("q",), ("m",)),
    reference=lambda cfg, t: (np.array([cfg["speed"] * t, cfg["speed"]]), np.array([cfg["speed"], 0.0])),
    feedback=toy_feedback,
    feedforward=lambda cfg: (lambda x_ref: np.array([cfg["bias"] * x_ref[0]])),
    check_feedback_change=toy_feedback_change,
)


@dataclass(frozen=True)
class ToyArm(system.System):
    def load(self, what: str):
        return TOY_DESIGN if what == "control" else super().load(what)


@pytest.fixture
def toy_arm(monkeypatch):
    """The registry with the toy arm `toy` beside the installed systems."""
    arm = ToyArm("toy", "one joint, one motor", ("q",), "", "", "", "", "", "", control="toy:TOY_DESIGN")
    installed_get, installed = system.get, system.names()
    monkeypatch.setattr(system, "get", lambda name: arm if name == "toy" else installed_get(name))
    monkeypatch.setattr(system, "names", lambda: installed + ("toy",))
    return arm
