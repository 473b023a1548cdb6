"""flex1: the single-link arm with a flexible joint driven by a DC motor (Spong 1987), plain numpy.

State x = (q1, q̇1, q2, q̇2): q1 the link angle from hanging straight down, q2 the motor angle after the gear
(on the link side, so the spring twist is q1 − q2); input i, the motor current [A].

    I q̈1 + b_link q̇1 + M g L sin q1 + k (q1 − q2) = 0        link
    J q̈2 + b q̇2 − k (q1 − q2) = k_t i                          rotor (J, b, k_t reflected through the gear)

At rest on q1* the spring alone holds the link against gravity, and the motor holds the spring:

    q2* = q1* + M g L sin q1* / k,        i* = M g L sin q1* / k_t.

The default values describe a 1 kg link whose centre of mass is 0.3 m from the joint, driven through a 100:1
gear and a series spring by a 60 W-class brushed DC motor (docs/adding-a-system.md gives the derivation).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from arm_common.parameters import Param

JOINT_NAMES = ("link", "motor")
MOTOR_NAMES = ("motor",)

FLEX1_MODEL_PARAMETERS = (
    Param("I", "float", 0.1, "link inertia about the joint", "kg·m²", min=1e-9, max=1e6),
    Param("J", "float", 0.034, "rotor inertia reflected to the link side (J_rotor·N²)", "kg·m²", min=1e-9, max=1e6),
    Param("k", "float", 100.0, "joint (spring) stiffness", "N·m/rad", min=1e-6, max=1e9),
    Param("M", "float", 1.0, "link mass", "kg", min=0.0, max=1e6),
    Param("L", "float", 0.3, "distance from the joint to the link's centre of mass", "m", min=0.0, max=100.0),
    Param("g", "float", 9.81, "gravity (0: a horizontal arm)", "m/s²", min=0.0, max=100.0),
    Param("k_t", "float", 2.6, "torque constant on the link side (k_t,motor·N)", "N·m/A", min=1e-9, max=1e6),
    Param("b", "float", 0.01, "motor viscous friction on the link side", "N·m·s/rad", min=0.0, max=1e6),
    Param("b_link", "float", 0.0, "link viscous friction (Spong's model has none)", "N·m·s/rad", min=0.0, max=1e6),
)


@dataclass(frozen=True)
class Flex1Params:
    I: float = 0.1
    J: float = 0.034
    k: float = 100.0
    M: float = 1.0
    L: float = 0.3
    g: float = 9.81
    k_t: float = 2.6
    b: float = 0.01
    b_link: float = 0.0

    @property
    def MgL(self) -> float:
        return self.M * self.g * self.L

    @classmethod
    def from_config(cls, config: dict) -> "Flex1Params":
        """From a node's validated parameters (any extra keys ignored)."""
        return cls(**{f.name: float(config[f.name]) for f in fields(cls) if f.name in config})


def derivative(p: Flex1Params, x: np.ndarray, current: float) -> np.ndarray:
    """ẋ of the state x under the motor current [A]."""
    q1, w1, q2, w2 = x
    twist = q1 - q2
    return np.array([w1,
                     -(p.b_link * w1 + p.MgL * math.sin(q1) + p.k * twist) / p.I,
                     w2,
                     (p.k_t * current - p.b * w2 + p.k * twist) / p.J])


def energy(p: Flex1Params, x: np.ndarray) -> float:
    """Kinetic + spring + gravity energy [J], zero hanging at rest: conserved without friction and current."""
    q1, w1, q2, w2 = x
    return 0.5 * p.I * w1 ** 2 + 0.5 * p.J * w2 ** 2 + 0.5 * p.k * (q1 - q2) ** 2 + p.MgL * (1.0 - math.cos(q1))


def equilibrium(p: Flex1Params, q1_star: float) -> tuple[np.ndarray, float]:
    """(x*, i*): the rest state on link angle q1* and the current that holds it."""
    tau_g = p.MgL * math.sin(q1_star)
    return np.array([q1_star, 0.0, q1_star + tau_g / p.k, 0.0]), tau_g / p.k_t


def linearise(p: Flex1Params, q1_star: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of ẋ = A (x − x*) + B (i − i*) about the rest state on q1*."""
    stiff_link = p.MgL * math.cos(q1_star) + p.k
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-stiff_link / p.I, -p.b_link / p.I, p.k / p.I, 0.0],
                  [0.0, 0.0, 0.0, 1.0],
                  [p.k / p.J, 0.0, -p.k / p.J, -p.b / p.J]])
    B = np.array([[0.0], [0.0], [0.0], [p.k_t / p.J]])
    return A, B
