"""An arm from its description: Pinocchio's rigid body, and the motors and springs of its actuators.

The published joints are every moving URDF joint in Pinocchio's order (the links, q ∈ Rⁿ), then one rotor per
elastic actuator, named by the actuator (θ ∈ Rᵉ, the rotor angle on the link side: motor angle / N). The state
interleaves them, x = (q1, q̇1, …, qn, q̇n, θ1, θ̇1, …): positions x[0::2], velocities x[1::2]. The input is the
current of every motor [A], actuators in the order of their joints.

Per actuator (reduction N, torque constant k_t, rotor inertia J_m, rotor friction b_m, all on the motor side):

- rigid: the joint gets τ = N k_t i − N² b_m q̇, and the reflected rotor inertia N² J_m joins the joint's
  diagonal of M (Pinocchio's ``armature``);
- elastic (spring k, damping d, link side), Spong's reduced model — the rotor's kinetic energy is its own spin
  ½ J_m N² θ̇² only (the gyroscopic coupling with the links is left out, as in flex1 and flex2):

      M(q) q̈ + C(q, q̇) q̇ + g(q) = τ_s − d_j q̇,      τ_s = k (θ − q) + d (θ̇ − q̇)
      J_m N² θ̈ = N k_t i − b_m N² θ̇ − τ_s

- none (a passive joint): its URDF damping only.

Every joint gets −d_j q̇ from its URDF ``<dynamics damping>``, which Pinocchio's ABA ignores.
`UrdfArm` is immutable: the state lives with the caller, as in Drake and Pinocchio (model apart from data).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from arm_urdf.description import Description
from arm_urdf.errors import UrdfError, one_line

STANDARD_GRAVITY = (0.0, 0.0, -9.81)   # m/s², along the base's −z
PASSIVE_TOLERANCE = 1e-9                # relative: the gravity torque on a passive joint that counts as none


@dataclass(frozen=True)
class JointLimits:
    """Per link joint, NaN where the URDF gives none: rad or m, rad/s or m/s, N·m or N."""
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def _frozen(values, dtype=float) -> np.ndarray:
    array = np.array(values, dtype=dtype)
    array.flags.writeable = False
    return array


class UrdfArm:
    """The model of a described arm (module docstring); build it once, call it with any state. It keeps one
    Pinocchio ``Data`` as its scratch space: one thread at a time.

    Parameters
    ----------
    description : the arm (lock fingers, add a payload on it first: `Description.locked`, `with_payload`).
    gravity : the gravity vector in the base frame [m/s²].
    default_reduction : gives every moving joint without a transmission an ideal motor of this reduction
        (None: such joints stay passive).
    overrides : ``{"ACTUATOR.attribute": value, "JOINT.damping": value}`` (`Description.with_overrides`).
    """

    def __init__(self, description: Description, *, gravity=STANDARD_GRAVITY, default_reduction=None,
                 overrides=None):
        self.description = description.with_default_actuators(default_reduction).with_overrides(overrides)
        self._refuse_mimic()
        try:
            self._model = pin.buildModelFromXML(self.description.rigid_body_xml())
        except (ValueError, RuntimeError) as error:   # what the reader's checks let through
            raise UrdfError(self.description.path, "<robot>", f"Pinocchio refused the rigid body ({one_line(error)})",
                            "a tree of links and joints") from None
        self._model.gravity.linear = np.array(gravity, dtype=float).reshape(3)
        self._data = self._model.createData()
        links = tuple(self._model.names[1:])
        self._n = len(links)
        actuators = [a for name in links for a in [self.description.actuator_of(name)] if a is not None]
        elastic = [a for a in actuators if a.elastic is not None]
        self.joint_names = links + tuple(a.name for a in elastic)
        self.motor_names = tuple(a.name for a in actuators)
        self.link_count, self.rotor_count = self._n, len(elastic)
        self.motor_joint = tuple(links.index(a.joint) for a in actuators)
        self.motor_rotor = tuple(self._n + elastic.index(a) if a.elastic is not None else None for a in actuators)
        reflected = [a.reduction ** 2 for a in actuators]
        self.torque_per_current = _frozen([a.reduction * a.motor.torque_constant for a in actuators])
        self.rotor_inertia = _frozen([r * a.motor.rotor_inertia for r, a in zip(reflected, actuators)])
        self.rotor_damping = _frozen([r * a.motor.viscous_friction for r, a in zip(reflected, actuators)])
        self.stiffness = _frozen([0.0 if a.elastic is None else a.elastic.stiffness for a in actuators])
        self.spring_damping = _frozen([0.0 if a.elastic is None else a.elastic.damping for a in actuators])
        self.current_limits = _frozen([a.motor.current_limit for a in actuators])
        self._build_matrices(actuators, links)
        self._refuse_massless(links)
        self.limits = self._limits(links)
        self._sealed = True

    def __setattr__(self, name, value):
        if getattr(self, "_sealed", False):
            raise AttributeError(f"UrdfArm is immutable: build another one instead of setting {name!r}")
        object.__setattr__(self, name, value)

    def _refuse_mimic(self) -> None:
        for joint in self.description.moving_joints:
            if joint.mimic is not None:
                raise UrdfError(self.description.path, f"joint {joint.name!r} <mimic>", "mimic joints are not modelled",
                                "a joint without <mimic>, or locked (Description.locked)")

    def _refuse_massless(self, links) -> None:
        """A joint that moves neither mass nor a rotor has no acceleration to compute (ABA would divide by 0)."""
        for j, name in enumerate(links, start=1):
            moved = [self._model.inertias[k] for k in self._model.subtrees[j]]
            if all(i.mass == 0.0 and not i.inertia.any() for i in moved) and self._model.armature[j - 1] == 0.0:
                raise UrdfError(self.description.path, f"joint {name!r}", "moves no mass",
                                "an <inertial> with mass on a link after the joint, or a motor's rotor_inertia")

    def _build_matrices(self, actuators, links) -> None:
        """The linear part of the dynamics, as matrices on the interleaved state (what `rates` and `linearise`
        share): every rate but the links' accelerations ẋ = G x + B_x i (the positions' rates and the rotors'
        rows), the link torques τ = L x + B_q i, stacked as one product; the spring torques τ_s = K_s x."""
        n, size = self._n, 2 * len(self.joint_names)
        self._linear, self._inputs = np.zeros((size + n, size)), np.zeros((size + n, len(actuators)))
        self._G, self._L = self._linear[:size], self._linear[size:]          # views: filled below
        self._Bx, self._Bq = self._inputs[:size], self._inputs[size:]
        self._Ks = np.zeros((self.rotor_count, size))
        self._G[np.arange(0, size, 2), np.arange(1, size, 2)] = 1.0
        damping = np.array([self.description.joint(name).damping for name in links])
        armature = np.zeros(n)
        for k, (j, p) in enumerate(zip(self.motor_joint, self.motor_rotor)):
            if p is None:
                self._Bq[j, k] = self.torque_per_current[k]
                armature[j] = self.rotor_inertia[k]
                damping[j] += self.rotor_damping[k]
                continue
            spring = self._Ks[p - n]
            spring[[2 * j, 2 * p, 2 * j + 1, 2 * p + 1]] = [-self.stiffness[k], self.stiffness[k],
                                                            -self.spring_damping[k], self.spring_damping[k]]
            self._L[j] = spring                                # a link has one actuator at most
            self._G[2 * p + 1] = -spring / self.rotor_inertia[k]
            self._G[2 * p + 1, 2 * p + 1] -= self.rotor_damping[k] / self.rotor_inertia[k]
            self._Bx[2 * p + 1, k] = self.torque_per_current[k] / self.rotor_inertia[k]
        self._L[np.arange(n), 2 * np.arange(n) + 1] -= damping
        self._model.armature = armature
        self.link_damping = _frozen(damping)
        self._twist = np.array([[j, p] for j, p in zip(self.motor_joint, self.motor_rotor) if p is not None],
                               dtype=int).reshape(self.rotor_count, 2)
        self._k = self.stiffness[[p is not None for p in self.motor_rotor]].copy()
        self._Jr = self.rotor_inertia[[p is not None for p in self.motor_rotor]].copy()
        self._size = size
        self._driven = np.array(self.motor_joint, dtype=int)
        self._passive = tuple(j for j in range(n) if j not in self.motor_joint)
        self._link_positions, self._link_rates = slice(0, 2 * n, 2), slice(1, 2 * n, 2)

    def _limits(self, links) -> JointLimits:
        def values(field):
            return _frozen([np.nan if getattr(self.description.joint(n).limit, field) is None
                            else getattr(self.description.joint(n).limit, field) for n in links])
        return JointLimits(values("lower"), values("upper"), values("velocity"), values("effort"))

    @property
    def state_size(self) -> int:
        return 2 * (self._n + self.rotor_count)

    # --- dynamics ----------------------------------------------------------------------------------------------

    def derivative(self, x: np.ndarray, current) -> np.ndarray:
        """ẋ of the state x under the motor currents [A] (module docstring)."""
        return self.rates(x, self.drive(current))

    def drive(self, current) -> np.ndarray:
        """What the currents do, computed once for a step whose currents are held: (B_x i, B_q i) stacked, the
        state's rates (N k_t i / (N² J_m) on the elastic rotors' accelerations), then the link torques (N k_t i
        on the joints of the rigid actuators)."""
        return self._inputs @ np.asarray(current, dtype=float)

    def rates(self, x: np.ndarray, drive: np.ndarray) -> np.ndarray:
        """ẋ of x under `drive(current)`: the simulator's inner loop, one matrix product for the linear part
        (rates and link torques together) and one ABA for the links' accelerations. Its every Python-level step
        counts (a 7-DOF ABA is ~3 µs): the slices are built once, the sum is taken in place."""
        both = self._linear.dot(x)
        both += drive
        xdot = both[:self._size]
        xdot[self._link_rates] = pin.aba(self._model, self._data, x[self._link_positions], x[self._link_rates],
                                         both[self._size:])
        return xdot

    def gravity(self, q) -> np.ndarray:
        """g(q) = ∂U/∂q on the link joints [N·m or N]."""
        return pin.computeGeneralizedGravity(self._model, self._data, np.asarray(q, dtype=float)).copy()

    def mass(self, q) -> np.ndarray:
        """M(q) of the links [kg·m²], with the reflected inertia N² J_m of the rigid actuators' rotors."""
        return pin.crba(self._model, self._data, np.asarray(q, dtype=float)).copy()

    def nonlinear(self, q, v) -> np.ndarray:
        """C(q, q̇) q̇ + g(q) [N·m or N]: what the links' torques must carry besides M q̈ and friction."""
        return pin.nonLinearEffects(self._model, self._data, np.asarray(q, dtype=float),
                                    np.asarray(v, dtype=float)).copy()

    def spring_torque(self, x: np.ndarray) -> np.ndarray:
        """τ_s = k (θ − q) + d (θ̇ − q̇) of every elastic actuator, in rotor order [N·m or N]."""
        return self._Ks @ x

    def energy(self, x: np.ndarray) -> float:
        """½ q̇ᵀ M q̇ + Σ ½ J_m N² θ̇² + Σ ½ k (θ − q)² + U(q) [J]: conserved without friction, damping or current."""
        x = np.asarray(x, dtype=float)
        q, v = x[0:2 * self._n:2], x[1:2 * self._n:2]
        twist = x[2 * self._twist[:, 1]] - x[2 * self._twist[:, 0]]
        kinetic = 0.5 * v @ self.mass(q) @ v + 0.5 * np.sum(self._Jr * x[2 * self._n + 1::2] ** 2)
        return float(kinetic + 0.5 * np.sum(self._k * twist ** 2)
                     + pin.computePotentialEnergy(self._model, self._data, q.copy()))

    # --- rest and linearisation --------------------------------------------------------------------------------

    def state(self, q, v=None) -> np.ndarray:
        """The state with the links at q (velocities v, default 0) and every rotor on its link (springs relaxed)."""
        q = np.asarray(q, dtype=float).reshape(self._n)
        v = np.zeros(self._n) if v is None else np.asarray(v, dtype=float).reshape(self._n)
        x = np.zeros(self.state_size)
        x[0:2 * self._n:2], x[1:2 * self._n:2] = q, v
        x[2 * self._twist[:, 1]], x[2 * self._twist[:, 1] + 1] = q[self._twist[:, 0]], v[self._twist[:, 0]]
        return x

    def equilibrium(self, q_star) -> tuple[np.ndarray, np.ndarray]:
        """(x*, i*): at rest on the link pose q*, the springs twisted to hold gravity (θ* = q* + g_j/k) and the
        currents holding the springs or the links (i* = g_j / (N k_t)). UrdfError when gravity pulls a passive
        joint: no current can hold it."""
        q = np.asarray(q_star, dtype=float).reshape(self._n)
        g = self.gravity(q)
        if self._passive:   # the check and its tolerance only where a joint has no motor (a reference's every step)
            tolerance = PASSIVE_TOLERANCE * (1.0 + np.max(np.abs(g), initial=0.0))
            for j in self._passive:
                if abs(g[j]) > tolerance:
                    raise UrdfError(self.description.path, f"joint {self.joint_names[j]!r}",
                                    f"passive, and gravity pulls it with {g[j]:.6g} at this pose",
                                    "a pose where gravity exerts no torque on the passive joints, or a motor on them")
        x = self.state(q)
        x[2 * self._twist[:, 1]] = q[self._twist[:, 0]] + g[self._twist[:, 0]] / self._k
        return x, g[self._driven] / self.torque_per_current

    def linearise(self, x_star, i_star) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of ẋ ≈ A (x − x*) + B (i − i*), in the interleaved layout.

        The links' accelerations q̈ = ABA(q, q̇, τ) with τ = L x + B_q i: their rows are Pinocchio's analytical
        ∂q̈/∂q and ∂q̈/∂q̇ (at the torque of (x*, i*)) in the links' own columns plus M⁻¹ L (springs and
        friction) in every column, and M⁻¹ B_q. The other rows are linear already: G and B_x.
        """
        A, Minv = self._state_matrix(x_star, i_star)
        B = self._Bx.copy()
        B[self._link_rates] = Minv @ self._Bq
        return A, B

    def state_matrix(self, x_star, i_star) -> np.ndarray:
        """A of `linearise` alone (the exponential stepper's Jacobian, at every refresh)."""
        return self._state_matrix(x_star, i_star)[0]

    def _state_matrix(self, x_star, i_star) -> tuple[np.ndarray, np.ndarray]:
        """(A, M⁻¹). M⁻¹ is Pinocchio's own buffer, overwritten by the next call on this arm: use it at once."""
        x = np.asarray(x_star, dtype=float)
        torque = self._Bq @ np.asarray(i_star, dtype=float) + self._L @ x
        ddq_dq, ddq_dv, Minv = pin.computeABADerivatives(self._model, self._data, x[self._link_positions],
                                                         x[self._link_rates], torque)
        A = self._G.copy()
        links = Minv @ self._L
        links[:, self._link_positions] += ddq_dq
        links[:, self._link_rates] += ddq_dv
        A[self._link_rates] = links
        return A, Minv

    # --- kinematics --------------------------------------------------------------------------------------------

    def link_placements(self, q) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Every link's frame in the base frame with the links at q: name -> (rotation (3, 3), origin (3,)) [m]."""
        pin.framesForwardKinematics(self._model, self._data, np.asarray(q, dtype=float))
        out = {}
        for link in self.description.links:
            if self._model.existFrame(link.name, pin.FrameType.BODY):   # a fixed joint may share its name
                placement = self._data.oMf[self._model.getFrameId(link.name, pin.FrameType.BODY)]
                out[link.name] = (placement.rotation.copy(), placement.translation.copy())
        return out

    # --- limits ------------------------------------------------------------------------------------------------

    def require_limits(self, fields=("lower", "upper")) -> None:
        """UrdfError naming the first link joint without one of the ``<limit>`` `fields`."""
        self.description.require_limits(self.joint_names[:self._n], fields)

    def within_limits(self, q, what: str = "set point") -> None:
        """UrdfError naming the first link joint whose position in q lies outside its ``<limit lower upper>``."""
        q = np.asarray(q, dtype=float).reshape(self._n)
        for j, name in enumerate(self.joint_names[:self._n]):
            low, high = self.limits.lower[j], self.limits.upper[j]
            if q[j] < low or q[j] > high:
                raise UrdfError(self.description.path, f"{what} of joint {name!r}", f"{q[j]:.6g} is outside the limits",
                                f"[{low:.6g}, {high:.6g}]")
