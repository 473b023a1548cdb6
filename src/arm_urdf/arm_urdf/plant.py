"""A `UrdfArm` behind the simulator's plant protocol (as `arm_flex1.plant`).

Two integrators over each control period, the currents of the step held (zoh) or the drive's law executed
(policy, for an arm whose every motor drives a rotor through a spring, as flex2's: its input matrix is then
constant):

- ``rk4``: `substeps` fixed RK4 sub-steps;
- ``exponential``: `substeps` frozen-Jacobian exponential-Euler sub-steps (`arm_sim.stiff_step`): exact for the
  linear part however stiff (a stiff spring with its damping on a light rotor puts a mode near −b_s/J), the
  nonlinear rest evaluated at every sub-step;
- ``auto``: exponential when the fastest mode of the linearisation at the initial state, λ, has |λ| h above
  `RK4_STABLE` at the sub-step h, else rk4.

/joint_states effort, per published joint (the current is the one of the step that ended at this state):
a link with a rigid actuator N k_t i, with an elastic one the spring's τ_s = k (θ − q) + d (θ̇ − q̇), a passive
link 0; a rotor N k_t i [N·m, or N for a prismatic joint].
"""
from __future__ import annotations

import math

import numpy as np

from arm_urdf.model import UrdfArm

INTEGRATORS = ("auto", "rk4", "exponential")
RK4_STABLE = 2.0   # |λ| h below RK4's stability bound on the negative real axis (≈ 2.785), with a margin


class UrdfPlant:
    """The immutable model, the period and its sub-steps (the state lives outside)."""

    def __init__(self, arm: UrdfArm, period: float, substeps: int, x0=None, integrator: str = "rk4"):
        if not period > 0.0 or int(substeps) < 1:
            raise ValueError(f"period must be > 0 s and substeps >= 1, got {period!r} and {substeps!r}")
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator {integrator!r} (allowed: {', '.join(INTEGRATORS)})")
        self.arm = arm
        self.joint_names = arm.joint_names
        self.motor_names = arm.motor_names
        self.substeps = int(substeps)
        self.h = float(period) / self.substeps
        self.x0 = arm.state(np.zeros(arm.link_count)) if x0 is None else np.array(x0, dtype=float)
        if self.x0.shape != (arm.state_size,):
            raise ValueError(f"x0 must hold {arm.state_size} values (position, velocity per joint), "
                             f"got {self.x0.size}")
        self._effort_of_current, self._effort_of_spring = _effort_matrices(arm)
        self._current = np.zeros(len(self.motor_names))   # the Jacobian's operating current
        self.integrator = self._chosen(integrator)
        self.stepper = self._exponential_stepper(period) if self.integrator == "exponential" else None

    @property
    def supports_policy(self) -> bool:
        """A policy law runs in the exponential stepper, which needs the input matrix constant: every motor
        behind a spring (its current acts on its rotor's row alone)."""
        return self.integrator == "exponential" and all(r is not None for r in self.arm.motor_rotor)

    def _chosen(self, integrator: str) -> str:
        if integrator != "auto":
            return integrator
        A, _ = self.arm.linearise(self.x0, self._current)
        return "exponential" if np.max(np.abs(np.linalg.eigvals(A))) * self.h > RK4_STABLE else "rk4"

    def _exponential_stepper(self, period: float):
        from arm_sim.stiff_step import ExponentialStepper
        _, B = self.arm.linearise(self.x0, self._current)
        return ExponentialStepper(self.arm.derivative, lambda x: self.arm.state_matrix(x, self._current), B,
                                  period, self.substeps)

    def initial_state(self) -> np.ndarray:
        return self.x0.copy()

    def statistics(self) -> dict:
        return {"jacobian_updates": self.stepper.jacobian_updates} if self.stepper is not None else {}

    def step(self, x: np.ndarray, law) -> np.ndarray:
        """x after one period under the law (its currents held, or its policy executed)."""
        self._current = np.asarray(law.current, dtype=float)
        if self.stepper is not None:
            return self.stepper.step(x, law)
        return self._rk4(x, law.current)

    def _rk4(self, x: np.ndarray, current) -> np.ndarray:
        """x_{j+1} = x_j + h/6 (k1 + 2 (k2 + k3) + k4), the sum taken in place in k2 (each k is a fresh array),
        in this order of operations."""
        f, h, drive = self.arm.rates, self.h, self.arm.drive(current)
        half, sixth = 0.5 * h, h / 6.0
        for _ in range(self.substeps):
            k1 = f(x, drive)
            k2 = f(x + half * k1, drive)
            k3 = f(x + half * k2, drive)
            k4 = f(x + h * k3, drive)
            k2 += k3
            k2 *= 2.0
            k2 += k1
            k2 += k4
            k2 *= sixth
            x = x + k2
        return x

    def measure(self, x: np.ndarray, current):
        """(positions, velocities, efforts) of the published joints (module docstring)."""
        effort = self._effort_of_current @ np.asarray(current, dtype=float)
        if self.arm.rotor_count:
            effort = effort + self._effort_of_spring @ self.arm.spring_torque(x)
        return x[0::2], x[1::2], effort


def _effort_matrices(arm: UrdfArm) -> tuple[np.ndarray, np.ndarray]:
    """effort = E_i @ currents + E_s @ spring torques: N k_t i on rigid links and on rotors, τ_s on elastic links."""
    by_current = np.zeros((len(arm.joint_names), len(arm.motor_names)))
    by_spring = np.zeros((len(arm.joint_names), arm.rotor_count))
    for k, (j, r) in enumerate(zip(arm.motor_joint, arm.motor_rotor)):
        if r is None:
            by_current[j, k] = arm.torque_per_current[k]
        else:
            by_current[r, k] = arm.torque_per_current[k]
            by_spring[j, r - arm.link_count] = 1.0
    return by_current, by_spring


def initial_state(arm: UrdfArm, config: dict) -> np.ndarray:
    """The sim's start: its full state `x0` where it gives one (a hand-written arm's), else its link positions
    `q0` (at rest, springs relaxed), else all zero."""
    if len(config.get("x0", ())) == arm.state_size:
        return np.array(config["x0"], dtype=float)
    q0 = np.asarray(config.get("q0", ()), dtype=float)
    if q0.size and q0.size != arm.link_count:
        raise ValueError(f"parameter 'q0' = {q0.tolist()!r} is invalid: allowed {arm.link_count} link positions "
                         f"({', '.join(arm.joint_names[:arm.link_count])}) or []")
    return arm.state(q0 if q0.size else np.zeros(arm.link_count))


def plant_from_config(config: dict) -> UrdfPlant:
    from arm_urdf.configured_arm import arm_from_config
    arm = arm_from_config(config)
    return UrdfPlant(arm, config["Ts"], substeps_of(config), initial_state(arm, config),
                     config.get("integrator", "auto"))


def substeps_of(config: dict) -> int:
    """The sim's `substeps`, or as many as its `max_substep` asks (a hand-written arm's that sets the sub-step's
    length, as rrr's)."""
    if "substeps" in config:
        return int(config["substeps"])
    return max(1, math.ceil(config["Ts"] / config["max_substep"] - 1e-9))
