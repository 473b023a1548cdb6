"""LQR about a set point, with optional integral action and gravity feedforward: flex2's LQR-PID for any arm.

    e = x̃ − x,    u = K e + K_i z + i_ff,    ż = (q̃ − q) of the driven links   (integral optional)

(A, B) = `model.linearise(x*, i*)` at the rest (x*, i*) = `model.equilibrium(q*)`. K (and K_i) minimise
∫ δxᵀ Q δx + δuᵀ R δu on that linearisation (augmented with ζ̇ = x − x̃ on the integrated positions when the
integral is on; K_i = the gain on ζ, as z = −ζ), continuous (`Ts` None) or on its zero-order-hold model at Ts
(discrete LQR: a sampled loop; its integral is exact over the step, the law's a sum of the sampled error, as
flex2's). Q and R default to Bryson's rule (`weights.bryson`), the integral's weights to
Q's position weights / T_i².

i_ff: ``reference`` — g(q̃)/(N k_t) at the reference of every call (the gravity feedforward); ``design`` — the
set point's i*; ``none`` — 0 (the integral must then carry gravity).

Anti-windup (flex2's): the integral stops while a motor sits at its current limit and the integral would push it
further (conditional integration).
"""
from __future__ import annotations

import numpy as np

from arm_control.model_based import weights
from arm_control.model_based.protocol import ArmModel, gravity_current, link_positions

FEEDFORWARDS = ("reference", "design", "none")


def lqr_gain(A, B, Q, R) -> np.ndarray:
    """K = R⁻¹ Bᵀ P, P the stabilising solution of Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0."""
    from scipy.linalg import solve_continuous_are
    P = _solved(solve_continuous_are, A, B, Q, R)
    return np.linalg.solve(R, B.T @ P)


def dlqr_gain(Ad, Bd, Q, R) -> np.ndarray:
    """K = (R + Bᵀ P B)⁻¹ Bᵀ P A, P the stabilising solution of the discrete Riccati equation."""
    from scipy.linalg import solve_discrete_are
    P = _solved(solve_discrete_are, Ad, Bd, Q, R)
    return np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)


def _solved(solver, A, B, Q, R) -> np.ndarray:
    try:
        return solver(A, B, Q, R)
    except (ValueError, np.linalg.LinAlgError) as error:
        raise ValueError(f"the LQR design has no stabilising solution ({' '.join(str(error).split())}): "
                         f"a mode neither the motors nor the weights reach (allowed: a set point and weights "
                         f"whose linearisation is stabilisable)") from None


def zoh(A, B, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation (Ad, Bd) of ẋ = A x + B u at the period Ts."""
    from scipy.linalg import expm
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    E = expm(block * Ts)
    return E[:n, :n], E[:n, n:]


class Lqr:
    def __init__(self, model: ArmModel, q_star, *, Q=None, R=None, integral: bool = False,
                 integral_time: float = weights.INTEGRAL_TIME, Q_integral=None, feedforward: str = "reference",
                 Ts: float | None = None, position_fraction: float = weights.POSITION_FRACTION):
        if feedforward not in FEEDFORWARDS:
            raise ValueError(f"feedforward {feedforward!r} (allowed: {', '.join(FEEDFORWARDS)})")
        self.model, self.feedforward, self.Ts = model, feedforward, Ts
        self.x_star, self.i_star = model.equilibrium(np.asarray(q_star, dtype=float))
        A, B = model.linearise(self.x_star, self.i_star)
        rule = Q is None or R is None
        if rule:
            Q_rule, R_rule = weights.bryson(model, position_fraction)
        self.Q = np.asarray(Q_rule if Q is None else Q, dtype=float)
        self.R = np.asarray(R_rule if R is None else R, dtype=float)
        self._integrated = 2 * np.array(sorted(set(model.motor_joint)), dtype=int) if integral \
            else np.zeros(0, dtype=int)
        self.Q_integral = None
        if integral:
            self.Q_integral = np.asarray(np.diag(np.diag(self.Q)[self._integrated] / integral_time ** 2)
                                         if Q_integral is None else Q_integral, dtype=float)
        self._A, self._B = self._augmented(A, B)
        self._Qa = self.Q if not integral else np.block(
            [[self.Q, np.zeros((len(self.Q), len(self._integrated)))],
             [np.zeros((len(self._integrated), len(self.Q))), self.Q_integral]])
        gain = self._gain()
        size = len(self.x_star)
        self.K, self.Ki = gain[:, :size], (gain[:, size:] if integral else None)
        self.z = np.zeros(len(self._integrated))
        self._no_current = np.zeros(len(model.motor_names))   # what an absent term adds, made once (read-only)
        self._no_current.flags.writeable = False
        self.poles = self._poles(gain)
        self._design = {"weights": "bryson" if rule else "given", "position_fraction": float(position_fraction),
                        "integral_time": float(integral_time) if integral else None}

    def _augmented(self, A, B):
        """(A, B) with ζ̇ = x − x̃ on the integrated positions appended (as is, without integral)."""
        c = len(self._integrated)
        if not c:
            return A, B
        C = np.zeros((c, len(A)))
        C[np.arange(c), self._integrated] = 1.0
        return np.block([[A, np.zeros((len(A), c))], [C, np.zeros((c, c))]]), np.vstack([B, np.zeros((c, B.shape[1]))])

    def _gain(self) -> np.ndarray:
        if self.Ts is None:
            return lqr_gain(self._A, self._B, self._Qa, self.R)
        return dlqr_gain(*zoh(self._A, self._B, self.Ts), self._Qa, self.R)

    def _poles(self, gain) -> np.ndarray:
        """The closed loop's eigenvalues, in s (a discrete design's z-plane ones mapped by log(z)/Ts)."""
        if self.Ts is None:
            return np.linalg.eigvals(self._A - self._B @ gain)
        Ad, Bd = zoh(self._A, self._B, self.Ts)
        return np.log(np.linalg.eigvals(Ad - Bd @ gain).astype(complex)) / self.Ts

    # --- the law -----------------------------------------------------------------------------------------------

    def feedforward_current(self, x_ref: np.ndarray) -> np.ndarray:
        if self.feedforward == "reference":
            return gravity_current(self.model, link_positions(x_ref, self.model))
        if self.feedforward == "design":
            return self.i_star
        return self._no_current

    def integral_current(self) -> np.ndarray:
        return self._no_current if self.Ki is None else self.Ki @ self.z

    def current(self, x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
        """The currents to hold over the step for state x and reference x̃ (before integrating this step) [A]."""
        e = np.asarray(x_ref, dtype=float) - np.asarray(x, dtype=float)
        return self.K @ e + self.integral_current() + self.feedforward_current(x_ref)

    def integrate(self, x: np.ndarray, x_ref: np.ndarray, dt: float, applied_current=None) -> None:
        """ż = q̃ − q over one step (forward Euler on the sampled error), unless a motor at its limit would be
        pushed further by it (conditional integration)."""
        if self.Ki is None:
            return
        dz = (np.asarray(x_ref, dtype=float) - np.asarray(x, dtype=float))[self._integrated] * dt
        if applied_current is not None:
            applied = np.asarray(applied_current, dtype=float)
            pushing = np.abs(applied) >= self.model.current_limits
            if np.any(pushing & (np.sign(self.Ki @ dz) == np.sign(applied))):
                return
        self.z = self.z + dz

    def reset(self) -> None:
        self.z = np.zeros(len(self._integrated))

    def record(self) -> dict:
        """The design, JSON-able: gains, weights (diagonals when diagonal), set point, closed-loop poles [1/s]."""
        poles = sorted(self.poles, key=lambda p: (p.real, p.imag))
        return {"law": "lqr", "motors": list(self.model.motor_names), "K": self.K.tolist(),
                "Ki": None if self.Ki is None else self.Ki.tolist(), "Q": _matrix(self.Q), "R": _matrix(self.R),
                "Q_integral": None if self.Q_integral is None else _matrix(self.Q_integral),
                "x_star": self.x_star.tolist(), "i_star": self.i_star.tolist(), "feedforward": self.feedforward,
                "Ts": self.Ts, "poles": [[float(p.real), float(p.imag)] for p in poles],
                "slowest_pole": float(max(p.real for p in poles)), "fastest_pole": float(min(p.real for p in poles)),
                **self._design}


def _matrix(M: np.ndarray):
    """A diagonal matrix as its diagonal, any other as rows."""
    return np.diag(M).tolist() if np.count_nonzero(M - np.diag(np.diag(M))) == 0 else M.tolist()
