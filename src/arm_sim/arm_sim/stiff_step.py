"""Exponential integration of a stiff plant together with the law it is driven by, over one control step.

The closed loop over a step is ż = F(z, τ) = f(z, U(z, τ)), with U the step's `MotorLaw`. We freeze its
Jacobian W = ∂F/∂z at the step's start and take `substeps` exponential-Euler sub-steps of length h:

    z_{j+1} = z_j + h φ1(hW) F(z_j, τ_j) + h² φ2(hW) ∂F/∂τ

φ1(A) = A⁻¹(e^A − I), φ2(A) = A⁻²(e^A − I − A). The step is exact for a linear plant with a law linear in
time, whatever the stiffness (the flex2 motor mode sits near −2.5·10⁶ s⁻¹ and the published closed loop near
−2.8·10⁶ s⁻¹), and the nonlinear residual is re-evaluated at every sub-step. φ1 and φ2 come from
`arm_sim.phi` (scaling and squaring, compiled) and are reused while the Jacobian's operating point stays close
(a cache keyed on the law's gain and the state's drift, checked at every sub-step), since a refresh costs
~20 µs and a step needs microseconds.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from arm_common.motor_law import MotorLaw

Derivative = Callable[[np.ndarray, np.ndarray], np.ndarray]
StateJacobian = Callable[[np.ndarray], np.ndarray]

# The max of an array without ndarray.max's Python-level wrapper: the drift check runs at every sub-step.
_largest = np.maximum.reduce


def phi_functions(hW: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ1(hW), φ2(hW), as contiguous arrays (the compiled sub-steps hand φ1 to BLAS)."""
    global _compiled_phi
    if _compiled_phi is None:   # numba loads at the first refresh, not with this module
        from arm_sim.phi_compiled import phi_functions as _compiled_phi
    return _compiled_phi(np.ascontiguousarray(hW, dtype=float))


_compiled_phi = None


class ExponentialStepper:
    """Integrates plant + `MotorLaw` over a control period with frozen-Jacobian exponential Euler.

    `f(x, U)` is the plant derivative, `state_jacobian(x)` its ∂f/∂x, `B` its (constant) ∂f/∂U.
    `refresh_tolerance` is the largest state drift (∞-norm) from the Jacobian's operating point before it is
    recomputed; 0 recomputes every step. `kernel`, where the plant has one, runs an unlimited law's whole step
    compiled, φ's refreshes included: `kernel(z, τs, h, φ1, φ2, operating point, tolerance, current, gain,
    reference, rate, B K, B K ṙ) -> (φ1, φ2, refreshes)` as `arm_flex2.kernel.step` (the plant's constants
    and the Jacobian's difference step bound); limited laws always run here.
    """

    def __init__(self, f: Derivative, state_jacobian: StateJacobian, B: np.ndarray, period: float,
                 substeps: int, refresh_tolerance: float = 1e-3, kernel: Callable | None = None):
        if period <= 0 or substeps < 1:
            raise ValueError("period must be > 0 and substeps >= 1")
        self._f, self._state_jacobian, self._B = f, state_jacobian, B
        self._kernel = kernel
        self._h = period / substeps
        self._substeps = substeps
        self._tolerance = refresh_tolerance
        self._quarter_tolerance_squared = 0.25 * refresh_tolerance ** 2
        self._cache_key: tuple | None = None
        self._cache_point: np.ndarray | None = None
        self._phi: tuple[np.ndarray, np.ndarray] | None = None
        self._feedback: np.ndarray | None = None   # B K of the closed inputs, for the law of `_cache_key`
        self.jacobian_updates = 0
        self._taus = [j * self._h for j in range(substeps)]      # each sub-step's τ
        self._taus_array = np.array(self._taus)
        self._taus_column = self._taus_array[:, None]
        self._all_closed = np.zeros(B.shape[1], dtype=bool)

    def _drifted(self, x: np.ndarray) -> bool:
        """|x − the operating point|∞ > tolerance. Since |d|∞ ≤ |d|₂, a 2-norm of at most half the tolerance
        (a margin far above the dot product's rounding) settles the common case with one BLAS call."""
        d = x - self._cache_point
        if d @ d <= self._quarter_tolerance_squared:
            return False
        return _largest(np.abs(d)) > self._tolerance

    def _phis(self, x: np.ndarray, law: MotorLaw, open_inputs: np.ndarray, gain_key: tuple):
        if self._cache_key != gain_key or self._cache_point is None or self._drifted(x):
            self._refresh(x, law, open_inputs, gain_key)
        return self._phi

    def _refresh(self, x: np.ndarray, law: MotorLaw, open_inputs: np.ndarray, gain_key: tuple):
        W = self._state_jacobian(x)
        if law.gain is not None:
            if self._cache_key != gain_key:   # B K changes with the law, not with the state
                self._feedback = self._B @ (law.gain * ~open_inputs[:, None])
            W = W - self._feedback
        self._phi = phi_functions(self._h * W)
        self._cache_key, self._cache_point = gain_key, x.copy()
        self.jacobian_updates += 1

    def step(self, x: np.ndarray, law: MotorLaw) -> np.ndarray:
        h, f = self._h, self._f
        limited = math.isfinite(law.current_limit)
        # The law is fixed over the step: its cache key, and whether its reference ramps (a zero ramp adds
        # nothing), are known once.
        gain_bytes = None if law.gain is None else law.gain.tobytes()
        open_inputs = self._all_closed
        gain_key = (gain_bytes, open_inputs.tobytes())
        ramps = law.gain is not None and bool(law.reference_rate.any())
        z = np.array(x, dtype=float)
        if self._kernel is not None and not limited:
            return self._compiled_substeps(z, law, gain_key, ramps)
        # Unlimited feedback: U = current + K (x̃ + dx̃/dt·τ − z) (MotorLaw.current_at), with the reference at
        # every sub-step's τ computed at once. A limited law clips and saturates: the law evaluates itself.
        references = (None if limited or law.gain is None
                      else law.reference + law.reference_rate * self._taus_column)
        ramp, ramp_from = None, None
        for j, tau in enumerate(self._taus):
            if limited:
                open_inputs = law.saturated(z, tau)
                gain_key = (gain_bytes, open_inputs.tobytes())
            # The operating point is checked at every sub-step: the first milliseconds of a cheap-control
            # transient move the state far within one control period.
            phi1, phi2 = phis = self._phis(z, law, open_inputs, gain_key)
            U = law.current_at(z, tau) if references is None else law.current + law.gain @ (references[j] - z)
            z = z + h * (phi1 @ f(z, U))
            if ramps:
                if ramp_from is not phis:
                    ramp, ramp_from = self._ramp(law, open_inputs, phi2), phis
                z = z + ramp
                if limited:
                    ramp_from = None
        return z

    def _ramp(self, law: MotorLaw, open_inputs: np.ndarray, phi2: np.ndarray) -> np.ndarray:
        """The reference's ramp, h² φ2 ∂F/∂τ: constant while φ and the open inputs are."""
        return self._h * self._h * (phi2 @ self._ramp_direction(law, open_inputs))

    def _ramp_direction(self, law: MotorLaw, open_inputs: np.ndarray) -> np.ndarray:
        """∂F/∂τ = B K ṙ over the closed inputs."""
        return self._B @ ((law.gain * ~open_inputs[:, None]) @ law.reference_rate)

    def _compiled_substeps(self, z: np.ndarray, law: MotorLaw, gain_key: tuple, ramps: bool) -> np.ndarray:
        """The step of an unlimited law in one call of the kernel, which refreshes φ itself where the state
        drifts; φ is refreshed here first only for a new gain (B K is computed here, once a gain)."""
        if self._cache_key != gain_key or self._cache_point is None:
            self._refresh(z, law, self._all_closed, gain_key)
        phi1, phi2 = self._phi
        feedback = None if law.gain is None else self._feedback
        ramp_direction = self._ramp_direction(law, self._all_closed) if ramps else None
        phi1, phi2, refreshes = self._kernel(z, self._taus_array, self._h, phi1, phi2, self._cache_point,
                                             self._tolerance, np.asarray(law.current, dtype=float), law.gain,
                                             law.reference, law.reference_rate, feedback, ramp_direction)
        self._phi = (phi1, phi2)
        self.jacobian_updates += refreshes
        return z
