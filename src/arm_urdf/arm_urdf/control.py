"""An arm from a URDF on arm_control's generic nodes (`ControlDesign`): its reference (arm_urdf.references),
its feedback designed from the model (LQR, PD with gravity compensation, computed torque:
arm_control.model_based), and its gravity feedforward g(q̃)/(N k_t).

The feedback's gains come from the model and the design rule's weights, never typed by hand. With the LQR the
gravity feedforward is the feedforward node's (`feedforward=gravity`), as flex2's; PD with gravity compensation
and computed torque carry gravity in their own law.
"""
from __future__ import annotations

import numpy as np

from arm_control.control_design import ControlDesign
from arm_control.model_based.computed_torque import ComputedTorque
from arm_control.model_based.lqr import Lqr
from arm_control.model_based.pd_gravity import PdGravity
from arm_control.model_based.protocol import gravity_current, link_positions
from arm_urdf import references
from arm_urdf.configured_arm import arm_from_config
from arm_urdf.control_parameters import (URDF_FEEDBACK_PARAMETERS, URDF_FEEDFORWARD_PARAMETERS,
                                         URDF_REFERENCE_PARAMETERS)


class ModelFeedback:
    """A model-based law as the lqr_pid node runs it: `current(x, x̃, dx̃/dt)` held over the step (the rate
    gives computed torque its accelerations), `integrate`, and the integral state `z` (kept across a live
    re-design)."""

    def __init__(self, law, model):
        self._law, self._model = law, model

    def current(self, x, x_ref, rate=None) -> np.ndarray:
        if isinstance(self._law, ComputedTorque):
            acceleration = None if rate is None else np.asarray(rate, dtype=float)[1:2 * self._model.link_count:2]
            return self._law.current(x, x_ref, acceleration)
        return self._law.current(x, x_ref)

    def integrate(self, x, x_ref, dt: float, applied_current=None) -> None:
        if isinstance(self._law, Lqr):
            self._law.integrate(x, x_ref, dt, applied_current)

    @property
    def z(self):
        return getattr(self._law, "z", None)

    @z.setter
    def z(self, value) -> None:
        if isinstance(self._law, Lqr) and value is not None and len(value) == len(self._law.z):
            self._law.z = np.asarray(value, dtype=float)


def law_of(model, cfg: dict):
    """The feedback law the parameters ask for, designed about the set point."""
    _, goal = references.poses(model, cfg)
    if cfg["controller"] == "lqr":
        Ts = cfg["Ts"] if cfg["lqr_design"] == "discrete" else None
        return Lqr(model, goal, integral=cfg["integral"], integral_time=cfg["integral_time"], feedforward="none",
                   Ts=Ts, position_fraction=cfg["position_fraction"])
    bandwidth = np.asarray(cfg["bandwidth"], dtype=float) if len(cfg["bandwidth"]) else None
    design = PdGravity if cfg["controller"] == "pd_gravity" else ComputedTorque
    return design(model, goal, bandwidth=bandwidth, position_fraction=cfg["position_fraction"])


def feedback(cfg: dict) -> tuple[ModelFeedback, dict]:
    """(law, design record): ValueError, one line, when the model or the weights give no law."""
    model = arm_from_config(cfg)
    law = law_of(model, cfg)
    motor_links = {m: model.joint_names[j] for m, j in zip(model.motor_names, model.motor_joint)}
    return ModelFeedback(law, model), {**law.record(), "command": "zoh", "motor_links": motor_links}


def feedforward(cfg: dict):
    model = arm_from_config(cfg)
    return lambda x_ref: gravity_current(model, link_positions(x_ref, model))


def names(cfg: dict) -> tuple[tuple, tuple]:
    model = arm_from_config(cfg)
    return model.joint_names, model.motor_names


CONTROL = ControlDesign(
    reference_parameters=URDF_REFERENCE_PARAMETERS,
    feedback_parameters=URDF_FEEDBACK_PARAMETERS,
    feedforward_parameters=URDF_FEEDFORWARD_PARAMETERS,
    names=names,
    reference=lambda cfg, t: references.reference(arm_from_config(cfg), cfg, t),
    feedback=feedback,
    feedforward=feedforward,
)
