"""PD with gravity compensation, per motor, on the position the motor moves directly:

    i_k = g_j(q̃) / (N k_t)  +  K_p,k (p̃_k − p_k)  +  K_d,k (ṗ̃_k − ṗ_k)      [A]

p_k is the motor's link position (rigid drive) or its rotor's (elastic drive), j its joint, q̃ the reference's
link positions. On an elastic joint the rotor's set point p̃ holds the spring twist that carries gravity,
θ̃ = q̃ + g_j(q̃)/k (`protocol.reference_state` builds such an x̃), so at rest the link sits on q̃ exactly.

Gains from the model: each motor a critically damped (ζ = 1 by default) second-order loop of bandwidth ω_k on
the inertia J_k it moves (`weights.joint_inertias` at the design pose):

    K_p,k = J_k ω_k² / (N k_t),    K_d,k = 2 ζ ω_k J_k / (N k_t)      [A/rad, A·s/rad]

ω_k by `weights.bandwidths` unless given.
"""
from __future__ import annotations

import numpy as np

from arm_control.model_based import weights
from arm_control.model_based.protocol import ArmModel, gravity_current, link_positions, motor_positions


class PdGravity:
    def __init__(self, model: ArmModel, q_design, *, bandwidth=None, damping_ratio: float = 1.0,
                 position_fraction: float = weights.POSITION_FRACTION):
        self.model = model
        q_design = np.asarray(q_design, dtype=float)
        inertia = weights.joint_inertias(model, q_design)
        self.bandwidth = weights.bandwidths(model, q_design, position_fraction) if bandwidth is None \
            else weights.given_bandwidths(model, bandwidth)
        self.damping_ratio = float(damping_ratio)
        self.Kp = inertia * self.bandwidth ** 2 / model.torque_per_current
        self.Kd = 2.0 * self.damping_ratio * self.bandwidth * inertia / model.torque_per_current
        self._position = 2 * motor_positions(model)      # the state indices of each motor's position
        self._rate = self._position + 1
        self._design = {"q_design": q_design.tolist(), "position_fraction": float(position_fraction),
                        "bandwidth_given": bandwidth is not None}

    def current(self, x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
        """The currents to hold over the step, for state x and reference x̃ [A]."""
        x, x_ref = np.asarray(x, dtype=float), np.asarray(x_ref, dtype=float)
        p, v = self._position, self._rate
        return (gravity_current(self.model, link_positions(x_ref, self.model))
                + self.Kp * (x_ref[p] - x[p]) + self.Kd * (x_ref[v] - x[v]))

    def record(self) -> dict:
        """The design, JSON-able: gains [A/rad, A·s/rad], bandwidths [rad/s], and the rule that chose them."""
        return {"law": "pd_gravity", "motors": list(self.model.motor_names), "Kp": self.Kp.tolist(),
                "Kd": self.Kd.tolist(), "bandwidth": self.bandwidth.tolist(), "damping_ratio": self.damping_ratio,
                **self._design}
