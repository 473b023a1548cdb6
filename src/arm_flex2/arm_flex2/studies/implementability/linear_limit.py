"""The linear estimate of the largest stable zoh period: Ts for which the sampled closed loop Ad − Bd·K stays
Schur-stable at every linearisation of flex2 along a reference trajectory.

With (Ad, Bd) the exact zero-order-hold model of ẋ = A x + B u at Ts (`arm_flex2.gains.zoh_model`) and the law
u = −K x held over each step, the loop x_{k+1} = (Ad − Bd K) x_k is stable when every eigenvalue of Ad − Bd K
lies inside the unit circle. A = ∂f/∂x is taken at the reference state x̃(t) of each sampled t, its velocities
included (they enter the Coriolis terms), and at any further state asked for (x(0) = 0, the start every run
passes through).
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from arm_flex2 import gains, model
from arm_flex2.references import reference


def schur_stable(As: list[np.ndarray], B: np.ndarray, K: np.ndarray, Ts: float) -> bool:
    """True when max |λ(Ad − Bd K)| < 1 at period Ts [s] for every A of `As` (a non-finite Ad, from an unstable
    A over a long Ts, counts as unstable)."""
    for A in As:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")          # expm of an unstable A over a long Ts overflows
            Ad, Bd = gains.zoh_model(A, B, Ts)
            M = Ad - Bd @ K
        if not np.all(np.isfinite(M)) or np.max(np.abs(np.linalg.eigvals(M))) >= 1.0:
            return False
    return True


def linearisations(params: model.Flex2Params, reference_kind: str, t_samples, extra_states=()) -> list:
    """A = ∂f/∂x at x̃(t) for each sampled t [s] (velocities of x̃ included), then at each extra state."""
    states = [reference(reference_kind, float(t))[0] for t in t_samples]
    states += [np.asarray(x, dtype=float) for x in extra_states]
    return [model.jacobian(params, x) for x in states]


def bracket_on_grid(stable, lo: float, hi: float, per_decade: int) -> tuple[float, float] | None:
    """Scan Ts = lo·r, lo·r², … (r = 10^(1/per_decade)) up to `hi`: (the last stable period, the first one
    `stable(Ts)` refuses), or None when every period up to `hi` is stable. `lo` must be stable."""
    step = 10.0 ** (1.0 / per_decade)
    a = lo
    while a * step <= hi:
        if not stable(a * step):
            return a, a * step
        a *= step
    return None


def bisect_log(stable, a: float, b: float, rel_tol: float) -> float:
    """The stable end of [a, b] (a stable, b not) narrowed by geometric bisection until b / a ≤ 1 + rel_tol."""
    while b / a > 1.0 + rel_tol:
        mid = math.sqrt(a * b)
        a, b = (mid, b) if stable(mid) else (a, mid)
    return a


def linear_zoh_limit(params: model.Flex2Params, K: np.ndarray, reference_kind: str, t_samples,
                     extra_states=(), lo: float = 1e-9, hi: float = 1.0, per_decade: int = 8,
                     rel_tol: float = 1e-3) -> float:
    """Largest Ts [s] with Ad − Bd·K Schur-stable at every linearisation A(x̃(t)), t ∈ t_samples (and at each of
    `extra_states`): the worst over the trajectory.

    Ts is scanned upward on a log grid (`per_decade` points per decade from `lo`) to the first unstable
    point, then bisected on a log scale to `rel_tol`: the result is the first loss of stability (any stable
    islands above it are not real design room). Returns 0.0 if already unstable at `lo`, `hi` if never.
    """
    As = linearisations(params, reference_kind, t_samples, extra_states)
    B = model.input_matrix(params)

    def stable(Ts):
        return schur_stable(As, B, K, Ts)

    if not stable(lo):
        return 0.0
    bracket = bracket_on_grid(stable, lo, hi, per_decade)
    if bracket is None:
        return hi
    return bisect_log(stable, *bracket, rel_tol)
