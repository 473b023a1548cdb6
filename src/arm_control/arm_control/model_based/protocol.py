"""What a model-based law needs of an arm's model: the duck type every law here is written against.

`arm_urdf.model.UrdfArm` is one; a hand-written model that has these members is another. The state layout is
the stack's: the published joints (n links, then one rotor per elastic motor) with position = x[0::2] and
velocity = x[1::2]; the input is a current per motor [A].
"""
from __future__ import annotations

from typing import Protocol

import numpy as np


class ArmModel(Protocol):
    joint_names: tuple[str, ...]        # published joints: the links, then the rotors
    motor_names: tuple[str, ...]
    link_count: int                     # n: the first n published joints are links
    rotor_count: int
    motor_joint: tuple[int, ...]        # per motor, the link joint it drives
    motor_rotor: tuple                  # per motor, its rotor's published index, or None (a rigid drive)
    torque_per_current: np.ndarray      # per motor, N k_t [N·m/A] on the link side
    rotor_inertia: np.ndarray           # per motor, N² J_m [kg·m²]
    rotor_damping: np.ndarray           # per motor, N² b_m [N·m·s/rad]
    stiffness: np.ndarray               # per motor, the spring's k [N·m/rad], 0 for a rigid drive
    link_damping: np.ndarray            # per link, its viscous damping (with its rigid motor's friction)
    current_limits: np.ndarray          # per motor [A], inf for none
    limits: object                      # .lower, .upper, .velocity, .effort per link, NaN for none

    def gravity(self, q) -> np.ndarray: ...                     # g(q) [N·m]
    def mass(self, q) -> np.ndarray: ...                        # M(q), rigid rotors' N² J_m included
    def nonlinear(self, q, v) -> np.ndarray: ...                # C(q, q̇) q̇ + g(q)
    def equilibrium(self, q_star) -> tuple[np.ndarray, np.ndarray]: ...   # (x*, i*)
    def linearise(self, x_star, i_star) -> tuple[np.ndarray, np.ndarray]: ...   # (A, B)
    def require_limits(self, fields) -> None: ...               # ValueError naming a joint without them


def motor_positions(model: ArmModel) -> np.ndarray:
    """Per motor, the published joint whose position it moves directly: its rotor, or its link."""
    return np.array([j if r is None else r for j, r in zip(model.motor_joint, model.motor_rotor)], dtype=int)


def link_positions(x: np.ndarray, model: ArmModel) -> np.ndarray:
    return np.asarray(x, dtype=float)[0:2 * model.link_count:2]


def link_velocities(x: np.ndarray, model: ArmModel) -> np.ndarray:
    return np.asarray(x, dtype=float)[1:2 * model.link_count:2]


def gravity_current(model: ArmModel, q) -> np.ndarray:
    """i = g_j(q) / (N k_t) per motor [A]: the currents that hold the links at q at rest (through the springs
    of elastic joints, which then carry g_j)."""
    return model.gravity(q)[list(model.motor_joint)] / model.torque_per_current


def reference_state(model: ArmModel, q, v=None) -> np.ndarray:
    """The full reference x̃ for links at q moving at v (default 0): every rotor at its link's position plus the
    spring twist that holds gravity there (g_j / k), moving at its link's velocity. What the laws expect as
    x_ref. Refused (as `equilibrium` refuses) where gravity pulls a passive joint."""
    x, _ = model.equilibrium(q)
    if v is not None:
        v = np.asarray(v, dtype=float)
        x[1:2 * model.link_count:2] = v
        for j, r in zip(model.motor_joint, model.motor_rotor):
            if r is not None:
                x[2 * r + 1] = v[j]
    return x
