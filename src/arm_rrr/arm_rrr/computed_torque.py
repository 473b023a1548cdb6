"""Computed-torque control with PD on the joint errors for the planar RRR arm (system ``rrr``), pure numpy.

With the joint errors e = q_ref − q, ė = q̇_ref − q̇ and diagonal gains K_p, K_d,

    τ = M̂(q) (q̈_ref + K_d ė + K_p e) + ĉ(q, q̇) + ĝ(q),

where M̂, ĉ, ĝ are the controller's model of the arm (``RrrParams``; it may differ from the plant's for robustness
studies). If the model is exact, substituting into τ = M q̈ + c + g leaves the decoupled linear error dynamics

    ë + K_d ė + K_p e = 0,

one per joint: choosing K_p = ω_n², K_d = 2 ζ ω_n gives natural frequency ω_n and damping ζ
(``from_natural_frequency``). Standard reference: Siciliano et al., Robotics (2009), section 8.5.2.
"""
from __future__ import annotations

import numpy as np

from arm_rrr.model import DEFAULT_PARAMS, RrrParams, coriolis, gravity, mass_matrix


def _diagonal_gain(name: str, value) -> np.ndarray:
    gain = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy()
    if not np.all(np.isfinite(gain)) or np.any(gain < 0.0):
        raise ValueError(f"{name} must be finite and >= 0 (a scalar or three values), got {value!r}")
    gain.setflags(write=False)
    return gain


class ComputedTorquePD:
    """τ = M(q)(q̈_ref + K_d ė + K_p e) + c(q, q̇) + g(q) (module docstring).

    kp [1/s²] and kd [1/s]: a scalar or three per-joint values (diagonal gains), >= 0. params: the model the law
    uses. Stateless: every call depends only on its arguments.
    """

    def __init__(self, kp, kd, params: RrrParams = DEFAULT_PARAMS):
        self.kp = _diagonal_gain("kp", kp)
        self.kd = _diagonal_gain("kd", kd)
        self.params = params

    @classmethod
    def from_natural_frequency(cls, omega_n, zeta=1.0, params: RrrParams = DEFAULT_PARAMS) -> "ComputedTorquePD":
        """Gains K_p = ω_n², K_d = 2 ζ ω_n for error dynamics of natural frequency ω_n [rad/s], damping ζ."""
        omega_n = np.asarray(omega_n, dtype=float)
        zeta = np.asarray(zeta, dtype=float)
        if np.any(omega_n <= 0.0) or np.any(zeta < 0.0):
            raise ValueError(f"need omega_n > 0 and zeta >= 0, got {omega_n}, {zeta}")
        return cls(omega_n ** 2, 2.0 * zeta * omega_n, params)

    def commanded_acceleration(self, q, qd, q_ref, qd_ref, qdd_ref) -> np.ndarray:
        """The outer-loop acceleration v = q̈_ref + K_d ė + K_p e."""
        e = np.asarray(q_ref, dtype=float) - np.asarray(q, dtype=float)
        e_dot = np.asarray(qd_ref, dtype=float) - np.asarray(qd, dtype=float)
        return np.asarray(qdd_ref, dtype=float) + self.kd * e_dot + self.kp * e

    def torque(self, q, qd, q_ref, qd_ref, qdd_ref) -> np.ndarray:
        """Joint torques τ [N m] for the measured (q, q̇) and the reference (q_ref, q̇_ref, q̈_ref); broadcasts."""
        v = self.commanded_acceleration(q, qd, q_ref, qd_ref, qdd_ref)
        inertia = mass_matrix(q, self.params)
        return (inertia @ v[..., None])[..., 0] + coriolis(q, qd, self.params) + gravity(q, self.params)

    __call__ = torque


def controller_from_config(c: dict) -> ComputedTorquePD:
    """The law of an `rrr_controller` configuration (its parameter names; the arm's model among them)."""
    from arm_rrr.parameters import model_from_config
    return ComputedTorquePD.from_natural_frequency(c["omega_n"], c["zeta"], model_from_config(c))
