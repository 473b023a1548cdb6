"""Computed torque:

    τ = M_r(q) (q̈_d + K_d (ṗ̃ − ṗ) + K_p (p̃ − p)) + C(q, q̇) q̇ + g(q) + D_r ṗ,     i_k = τ_j / (N k_t)

with p the positions each motor moves directly (`protocol.motor_positions`): the links on a rigid arm, where
this cancels the model exactly and every link's error obeys ë + K_d ė + K_p e = 0. On an elastic arm it is the
rigid approximation (the springs taken as infinitely stiff): M_r adds each elastic rotor's N² J_m to its link's
diagonal, D_r is its rotor friction N² b_m, and the feedback is on the rotors (collocated: feeding back the link
through the spring destabilises an undamped spring mode), against the rotor references that carry the spring
twist holding gravity (`protocol.reference_state`), so that at rest the links sit on q̃ exactly. It holds while
the bandwidth stays well below the springs' frequencies (`weights.bandwidths` caps it there).

Gains: K_p = ω², K_d = 2 ζ ω per link (ω by `weights.bandwidths` at the design pose unless given). Every link
needs a motor: a passive joint cannot be given its torque.
"""
from __future__ import annotations

import numpy as np

from arm_control.model_based import weights
from arm_control.model_based.protocol import ArmModel, link_positions, link_velocities, motor_positions


class ComputedTorque:
    def __init__(self, model: ArmModel, q_design, *, bandwidth=None, damping_ratio: float = 1.0,
                 position_fraction: float = weights.POSITION_FRACTION):
        n = model.link_count
        passive = [model.joint_names[j] for j in range(n) if j not in model.motor_joint]
        if passive:
            raise ValueError(f"computed torque needs a motor on every link: joint {passive[0]!r} is passive "
                             f"(allowed: a transmission on it, a default reduction, or another law)")
        self.model = model
        q_design = np.asarray(q_design, dtype=float)
        omega = weights.bandwidths(model, q_design, position_fraction) if bandwidth is None \
            else weights.given_bandwidths(model, bandwidth)
        self.damping_ratio = float(damping_ratio)
        order = list(model.motor_joint)
        self.bandwidth = np.empty(n)
        self.bandwidth[order] = omega
        self.Kp = self.bandwidth ** 2
        self.Kd = 2.0 * self.damping_ratio * self.bandwidth
        elastic = np.array([r is not None for r in model.motor_rotor], dtype=bool)
        added = np.zeros(n)
        added[order] = np.where(elastic, model.rotor_inertia, 0.0)
        self._added_inertia = np.diag(added)
        self._rotor_damping = np.zeros(n)
        self._rotor_damping[order] = np.where(elastic, model.rotor_damping, 0.0)
        self._fed_back = np.empty(n, dtype=int)      # per link, the state index of the position its motor moves
        self._fed_back[order] = 2 * motor_positions(model)
        self._fed_back_rate = self._fed_back + 1
        self._motor_joint = order
        self._design = {"q_design": q_design.tolist(), "position_fraction": float(position_fraction),
                        "bandwidth_given": bandwidth is not None, "rigid_approximation": bool(elastic.any())}

    def torque(self, x: np.ndarray, x_ref: np.ndarray, acceleration=None) -> np.ndarray:
        """τ on the links [N·m]; `acceleration` is the reference's q̈_d (default 0)."""
        model = self.model
        x, x_ref = np.asarray(x, dtype=float), np.asarray(x_ref, dtype=float)
        q, v = link_positions(x, model), link_velocities(x, model)
        p, rate = self._fed_back, self._fed_back_rate
        a = self.Kd * (x_ref[rate] - x[rate]) + self.Kp * (x_ref[p] - x[p])
        if acceleration is not None:
            a = a + np.asarray(acceleration, dtype=float)
        inertia = model.mass(q) + self._added_inertia
        return inertia @ a + model.nonlinear(q, v) + model.link_damping * v + self._rotor_damping * x[rate]

    def current(self, x: np.ndarray, x_ref: np.ndarray, acceleration=None) -> np.ndarray:
        """The currents to hold over the step [A]."""
        return self.torque(x, x_ref, acceleration)[self._motor_joint] / self.model.torque_per_current

    def record(self) -> dict:
        """The design, JSON-able: K_p [1/s²], K_d [1/s] per link, and each link's error poles."""
        poles = [np.roots([1.0, kd, kp]) for kp, kd in zip(self.Kp, self.Kd)]
        return {"law": "computed_torque", "links": list(self.model.joint_names[:self.model.link_count]),
                "Kp": self.Kp.tolist(), "Kd": self.Kd.tolist(), "bandwidth": self.bandwidth.tolist(),
                "damping_ratio": self.damping_ratio,
                "poles": [[[float(p.real), float(p.imag)] for p in sorted(ps, key=lambda z: (z.real, z.imag))]
                          for ps in poles], **self._design}
