"""rpp: cylindrical RPP arm, decoupled per-joint plant models and forward kinematics (docs/rpp.md).

Joint 1 is revolute (θ1), joints 2 and 3 are prismatic (d2 vertical, d3 radial). The source controls each joint
on its own decoupled linear model, u = joint torque/force → joint position. Its coupled dynamics (eqs 6-8) are
printed with visible errors, so the plant here is the decoupled models, the ones the source controls.

The source gives the decoupled models twice, and the two sets do not agree:

- transfer functions (eqs 20-22), on which the PID gains of Table 2 were tuned:

      G1 = 20/(20s² − 2.5s + 1),   G2 = 2/(2s² + 1),   G3 = 5/(10s² + 1)

  (G1 has poles 0.0625 ± 0.215j: open-loop unstable; G2 and G3 are undamped oscillators).
- state-space models (section 3.2, "linearised about θ1 = 90°"), on which the LQR gains were computed. Their
  transfer functions from u to the first state are

      joint 1: (−0.1s² − 0.5833)/(s (s + 100)(s² − 1.667))    (4 states; poles 0, −100, ±1.29)
      joint 2: −24.513/s²                                    (double integrator)
      joint 3: (1 − 2.5s²)/(s⁴ − 0.2)                          (4 states; zeros ±0.632, poles ±0.669, ±0.669j)

  None of them is a realisation of G1-G3: orders, gains and even the sign of the gain differ (the Table 2 PIDs
  with positive gains destabilise −24.513/s², and the published LQR gains destabilise G2). The printed C of
  joint 2, [[1, 1], [1, 1]], is the factor of Q = C'C rather than an output; the position is x[0] in every
  printed model (x[1] = ẋ[0] in all three).

So ``RppParams.model`` chooses the set:

- ``"transfer_function"`` (default): each G_i = b/(a2 s² + a1 s + a0) as x = (q, q̇),
  q̈ = (b u − a1 q̇ − a0 q)/a2. Default because it is physically a joint (position and velocity, what
  /joint_states carries), the source gives it first, and two of the three controllers (both PID forms) were tuned
  on it.
- ``"printed_state_space"``: section 3.2's A, B as printed, the model the published LQR gains belong to.

Each controller of the source is therefore run on the model it was designed on; the plots of the source compare
controllers that did not act on the same plant. ``step`` is exact for a zero-order-hold input (the models are
linear): x⁺ = Φ x + Γ u with [[Φ, Γ], [0, I]] = exp([[A, B], [0, 0]] dt).

Forward kinematics from DH table 1 (standard DH, T_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)):

    p = (a2 cos θ1 − d3 sin θ1,  a2 sin θ1 + d3 cos θ1,  d1 + d2),  d1 = 0.245, a2 = 0.11

Eq 1 of the source, p = (−sin θ1 (d3 + 0.35), cos θ1 (d3 + 0.35), 0.245 + d2), does not follow from its table:
the table puts a2 = 0.11 across the radial direction, eq 1 puts 0.35 along it (``printed_forward_kinematics``
keeps the printed formula for comparison).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

JOINT_NAMES = ("joint1", "joint2", "joint3")
MODELS = ("transfer_function", "printed_state_space")

# Eqs 20-22: (numerator, denominator) in descending powers of s, torque/force → position.
TRANSFER_FUNCTIONS = {
    "joint1": ((20.0,), (20.0, -2.5, 1.0)),
    "joint2": ((2.0,), (2.0, 0.0, 1.0)),
    "joint3": ((5.0,), (10.0, 0.0, 1.0)),
}

# Section 3.2 as printed: (A, B) per joint; x[0] is the joint position.
PRINTED_STATE_SPACE = {
    "joint1": (
        ((0.0, 1.0, 0.0, 0.0),
         (0.0, -100.0, 0.3, 0.0),
         (0.0, 0.0, 0.0, 1.0),
         (0.0, 0.0, 1.667, 0.0)),
        (0.0, -0.1, 0.0, -2.5),
    ),
    "joint2": (
        ((0.0, 1.0),
         (0.0, 0.0)),
        (0.0, -24.5130),
    ),
    "joint3": (
        ((0.0, 1.0, 0.0, 0.0),
         (0.0, 0.0, 1.0, 0.0),
         (0.0, 0.0, 0.0, 1.0),
         (0.2, 0.0, 0.0, 0.0)),
        (0.0, -2.5, 0.0, 1.0),
    ),
}


@dataclass(frozen=True)
class RppParams:
    """Immutable parameters of the RPP arm.

    model: which decoupled joint models form the plant, ``"transfer_function"`` (eqs 20-22) or
    ``"printed_state_space"`` (section 3.2); see the module docstring for why they differ.
    d1: base height of DH table 1 [m]; a2: link-2 offset of DH table 1 [m].
    """

    model: str = "transfer_function"
    d1: float = 0.245
    a2: float = 0.11

    def __post_init__(self):
        if self.model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}, got {self.model!r}")


def transfer_function_matrices(num, den) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of G = b/(a2 s² + a1 s + a0) with state (q, q̇): q̈ = (b u − a1 q̇ − a0 q)/a2."""
    if len(num) != 1 or len(den) != 3 or den[0] == 0:
        raise ValueError(f"expected b/(a2 s² + a1 s + a0), got num={num}, den={den}")
    (b,), (a2, a1, a0) = num, den
    return np.array([[0.0, 1.0], [-a0 / a2, -a1 / a2]]), np.array([0.0, b / a2])


def joint_matrices(model: str, joint: str) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of one joint (name in JOINT_NAMES) for the chosen model set; B is 1-D."""
    if joint not in JOINT_NAMES:
        raise ValueError(f"joint must be one of {JOINT_NAMES}, got {joint!r}")
    if model == "transfer_function":
        return transfer_function_matrices(*TRANSFER_FUNCTIONS[joint])
    if model == "printed_state_space":
        a, b = PRINTED_STATE_SPACE[joint]
        return np.array(a), np.array(b)
    raise ValueError(f"model must be one of {MODELS}, got {model!r}")


@functools.lru_cache(maxsize=64)
def zoh_discretization(model: str, joint: str, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Φ, Γ) of one joint: x(t+dt) = Φ x(t) + Γ u for u held over dt (exact for these linear models)."""
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt!r}")
    from scipy.linalg import expm   # scipy where a plant is discretised, not where the system is listed
    a, b = joint_matrices(model, joint)
    n = a.shape[0]
    augmented = np.zeros((n + 1, n + 1))
    augmented[:n, :n] = a
    augmented[:n, n] = b
    phi_gamma = expm(augmented * dt)
    return phi_gamma[:n, :n], phi_gamma[:n, n]


class RppPlant:
    """The three decoupled joints side by side: x = (x_joint1, x_joint2, x_joint3), u = (u1, u2, u3).

    The model (parameters) is immutable; the state vector lives apart and is passed in and returned.
    """

    joint_names = JOINT_NAMES
    n_inputs = 3

    def __init__(self, params: RppParams | None = None):
        self.params = params if params is not None else RppParams()
        sizes = [joint_matrices(self.params.model, j)[0].shape[0] for j in JOINT_NAMES]
        offsets = np.cumsum([0] + sizes)
        self._slices = tuple(slice(int(lo), int(hi)) for lo, hi in zip(offsets[:-1], offsets[1:]))
        self.n_states = int(offsets[-1])
        self._position_index = np.array([s.start for s in self._slices])

    def joint_slice(self, joint: int) -> slice:
        """Slice of joint `joint` (0, 1, 2) in the state vector."""
        return self._slices[joint]

    def initial_state(self) -> np.ndarray:
        """At rest at the origin of every joint model (all models are deviations from their operating point)."""
        return np.zeros(self.n_states)

    def output(self, x: np.ndarray) -> np.ndarray:
        """Joint positions (θ1, d2, d3): the first state of each joint."""
        return np.asarray(x, dtype=float)[self._position_index]

    def velocity(self, x: np.ndarray) -> np.ndarray:
        """Joint velocities: the second state of each joint (ẋ[0] = x[1] in every model)."""
        return np.asarray(x, dtype=float)[self._position_index + 1]

    def derivative(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """ẋ = A x + B u, joint by joint."""
        x, u = np.asarray(x, dtype=float), self._inputs(u)
        dx = np.empty(self.n_states)
        for j, (name, sl) in enumerate(zip(JOINT_NAMES, self._slices)):
            a, b = joint_matrices(self.params.model, name)
            dx[sl] = a @ x[sl] + b * u[j]
        return dx

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        """State after dt with u held constant over the step (exact zero-order hold)."""
        x, u = np.asarray(x, dtype=float), self._inputs(u)
        x_next = np.empty(self.n_states)
        for j, (name, sl) in enumerate(zip(JOINT_NAMES, self._slices)):
            phi, gamma = zoh_discretization(self.params.model, name, float(dt))
            x_next[sl] = phi @ x[sl] + gamma * u[j]
        return x_next

    def _inputs(self, u) -> np.ndarray:
        u = np.asarray(u, dtype=float).reshape(-1)
        if u.shape != (self.n_inputs,):
            raise ValueError(f"u must have {self.n_inputs} entries, got shape {u.shape}")
        return u


def dh_transform(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Standard DH homogeneous transform Rz(θ) Tz(d) Tx(a) Rx(α)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0.0, sa, ca, d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def dh_table(q, params: RppParams | None = None) -> tuple[tuple[float, float, float, float], ...]:
    """Rows (a, α, d, θ) of DH table 1 for q = (θ1, d2, d3)."""
    p = params if params is not None else RppParams()
    theta1, d2, d3 = (float(v) for v in q)
    return ((0.0, 0.0, p.d1, theta1), (p.a2, -np.pi / 2, d2, 0.0), (0.0, 0.0, d3, 0.0))


def forward_kinematics(q, params: RppParams | None = None) -> np.ndarray:
    """End-effector position (x, y, z) [m] from DH table 1: the product of the three DH transforms."""
    transform = np.eye(4)
    for row in dh_table(q, params):
        transform = transform @ dh_transform(*row)
    return transform[:3, 3]


def printed_forward_kinematics(q) -> np.ndarray:
    """Eq 1 as printed (inconsistent with DH table 1; kept only to compare)."""
    theta1, d2, d3 = (float(v) for v in q)
    return np.array([-np.sin(theta1) * (d3 + 0.35), np.cos(theta1) * (d3 + 0.35), 0.245 + d2])
