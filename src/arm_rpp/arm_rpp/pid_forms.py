"""PID forms of the rpp paper (docs/rpp.md), their conversions, and a discrete PID law.

Every form below is, without a derivative filter, an ideal parallel PID u = kp e + ki ∫e dt + kd ė
(``PidGains``); the form functions return those gains and, separately, the form's own transfer function
written straight from its equation (tests check one against the other).

    printed parallel (eq 9):   C(s) = K (1 + 1/(K Ti s) + Td s)      → kp = K,          ki = 1/Ti, kd = K Td
    textbook parallel:         C(s) = K (1 + 1/(Ti s) + Td s)        → kp = K,          ki = K/Ti, kd = K Td
    printed series (eq 10):    C(s) = (1 + s Td + s Ti K (1 + s Td))/(s Ti) = (K + 1/(Ti s)) (1 + Td s)
                                                                     → kp = K + Td/Ti,  ki = 1/Ti, kd = K Td
    textbook series:           C(s) = K (1 + 1/(Ti s)) (1 + Td s)    → kp = K (1 + Td/Ti), ki = K/Ti, kd = K Td

The printed forms (eqs 9, 10) share one convention: the integral gain is 1/Ti, not K/Ti. The source uses the
gains of Table 2 unchanged in both of its forms. ``DiscretePid`` runs any form through its parallel gains; with
its derivative filter a series form then differs from a filtered series realisation only near the filter pole.

Series ↔ parallel (textbook forms, Åström & Hägglund 2006), primes on the series parameters:

    series → parallel (eqs 11-13, eq 11 with its missing parentheses restored):
        K = K' (Ti' + Td')/Ti',   Ti = Ti' + Td',   Td = Ti' Td'/(Ti' + Td')
    parallel → series, possible only if Ti ≥ 4 Td (eqs 14-16, corrected):
        Ti' = Ti/2 (1 + √(1 − 4Td/Ti)),  Td' = Ti/2 (1 − √(1 − 4Td/Ti)),  K' = K/2 (1 + √(1 − 4Td/Ti))

Eqs 14-16 as printed take √((1 − 4Td)/Ti), which is the square root of a negative number for every joint of
Table 2 (Td > 0.25), and even where it is real they do not invert eqs 11-13 (``printed_parallel_to_series``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PidGains:
    """Ideal parallel gains: u = kp e + ki ∫e dt + kd de/dt."""

    kp: float
    ki: float
    kd: float


# --- the forms: gains -------------------------------------------------------------------------------------------

def printed_parallel_gains(K: float, Ti: float, Td: float) -> PidGains:
    """Eq 9, C = K (1 + 1/(K Ti s) + Td s)."""
    return PidGains(kp=K, ki=1.0 / Ti, kd=K * Td)


def textbook_parallel_gains(K: float, Ti: float, Td: float) -> PidGains:
    """C = K (1 + 1/(Ti s) + Td s)."""
    return PidGains(kp=K, ki=K / Ti, kd=K * Td)


def printed_series_gains(K: float, Ti: float, Td: float) -> PidGains:
    """Eq 10, C = (K + 1/(Ti s))(1 + Td s) = K + Td/Ti + 1/(Ti s) + K Td s."""
    return PidGains(kp=K + Td / Ti, ki=1.0 / Ti, kd=K * Td)


def textbook_series_gains(K: float, Ti: float, Td: float) -> PidGains:
    """C = K (1 + 1/(Ti s))(1 + Td s) = K (1 + Td/Ti) + K/(Ti s) + K Td s."""
    return PidGains(kp=K * (1.0 + Td / Ti), ki=K / Ti, kd=K * Td)


FORMS = {
    "printed_parallel": printed_parallel_gains,
    "textbook_parallel": textbook_parallel_gains,
    "printed_series": printed_series_gains,
    "textbook_series": textbook_series_gains,
}

# Table 2: (K, Ti, Td) per joint, used unchanged by the source in both of its forms.
TABLE2_GAINS = {
    "joint1": (10.0, 4.0, 0.45),
    "joint2": (30.0, 6.0, 0.35),
    "joint3": (20.0, 6.0, 0.90),
}


# --- the forms: transfer functions (numerator, denominator), descending powers of s -----------------------------

def printed_parallel_tf(K: float, Ti: float, Td: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq 9 over a common denominator: (K Ti Td s² + K Ti s + 1)/(Ti s)."""
    return np.array([K * Ti * Td, K * Ti, 1.0]), np.array([Ti, 0.0])


def textbook_parallel_tf(K: float, Ti: float, Td: float) -> tuple[np.ndarray, np.ndarray]:
    """K (Ti Td s² + Ti s + 1)/(Ti s)."""
    return K * np.array([Ti * Td, Ti, 1.0]), np.array([Ti, 0.0])


def printed_series_tf(K: float, Ti: float, Td: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq 10 literally: (1 + s Td + s Ti K (1 + s Td))/(s Ti) = (1 + Td s)(1 + K Ti s)/(Ti s)."""
    return np.polymul([Td, 1.0], [K * Ti, 1.0]), np.array([Ti, 0.0])


def textbook_series_tf(K: float, Ti: float, Td: float) -> tuple[np.ndarray, np.ndarray]:
    """K (1 + Ti s)(1 + Td s)/(Ti s)."""
    return K * np.polymul([Ti, 1.0], [Td, 1.0]), np.array([Ti, 0.0])


def pid_tf(gains: PidGains, n: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
    """C(s) of ``DiscretePid``'s continuous law: kp + ki/s + kd s/(1 + Tf s), Tf = kd/(kp n) (ideal if n = ∞)."""
    kp, ki, kd = gains.kp, gains.ki, gains.kd
    tf = derivative_filter_time(gains, n)
    if tf == 0.0:
        return np.array([kd, kp, ki]), np.array([1.0, 0.0])
    # (kp s + ki)(1 + Tf s) + kd s² over s (1 + Tf s)
    num = np.polyadd(np.polymul([kp, ki], [tf, 1.0]), [kd, 0.0, 0.0])
    return num, np.array([tf, 1.0, 0.0])


def derivative_filter_time(gains: PidGains, n: float) -> float:
    """Tf = Td/N with Td = kd/kp: N bounds the derivative's high-frequency gain at N·kp (0 if no filter)."""
    if not n > 0:
        raise ValueError(f"derivative filter N must be > 0, got {n!r}")
    if gains.kd == 0.0 or math.isinf(n):
        return 0.0
    if gains.kp == 0.0:
        raise ValueError("a derivative filter Td/N needs kp != 0 (Td = kd/kp)")
    return abs(gains.kd / gains.kp) / n


# --- conversions (textbook forms) -------------------------------------------------------------------------------

def series_to_parallel(K: float, Ti: float, Td: float) -> tuple[float, float, float]:
    """Textbook series (K', Ti', Td') → textbook parallel (K, Ti, Td), eqs 11-13."""
    return K * (Ti + Td) / Ti, Ti + Td, Ti * Td / (Ti + Td)


def parallel_to_series(K: float, Ti: float, Td: float) -> tuple[float, float, float]:
    """Textbook parallel (K, Ti, Td) → textbook series (K', Ti', Td'); needs Ti ≥ 4 Td (real zeros)."""
    disc = 1.0 - 4.0 * Td / Ti
    if disc < 0.0:
        raise ValueError(f"no series form: Ti = {Ti} < 4 Td = {4 * Td} (complex PID zeros)")
    root = math.sqrt(disc)
    return K / 2 * (1 + root), Ti / 2 * (1 + root), Ti / 2 * (1 - root)


def printed_parallel_to_series(K: float, Ti: float, Td: float) -> tuple[float, float, float]:
    """Eqs 14-16 exactly as printed; raises ValueError where they take the square root of a negative number."""
    arg = (1.0 - 4.0 * Td) / Ti
    if arg < 0.0:
        raise ValueError(f"eqs 14-16 take sqrt((1 - 4Td)/Ti) = sqrt({arg:.4g}) for Ti={Ti}, Td={Td}")
    root = math.sqrt(arg)
    return K / 2 * (1 + root), Ti / 2 * (1 - root), Td / 2 * (1 - root)


# --- the discrete law -------------------------------------------------------------------------------------------

ANTI_WINDUP = ("conditional", "back_calculation", "none")


class DiscretePid:
    """Per-sample PID u_k = P_k + I_k + D_k on the error e_k, for an output held over the next dt (ZOH).

        P_k = kp e_k
        D_k = Tf/(Tf + dt) D_{k-1} + kd/(Tf + dt) (e_k − e_{k-1})      backward Euler of kd s/(1 + Tf s)
        v_k = P_k + I_k + D_k,   u_k = sat(v_k)  to [u_min, u_max]
        I_{k+1} = I_k + dt ki e_k                                        anti_windup = "none"
        I_{k+1} = I_k + dt ki e_k, skipped while u_k is at a limit and ki e_k pushes further into it
                                                                         anti_windup = "conditional" (default)
        I_{k+1} = I_k + dt (ki e_k + (u_k − v_k)/Tt)                     anti_windup = "back_calculation"

    Derivative filter: Tf = Td/N with Td = kd/kp, so the derivative gain tops out at N·kp. The default N = 1000
    keeps the continuous closed-loop step responses of every Table 2 loop (all four forms, on G1-G3) within 1 % of
    the ideal PID's (0.76 % at worst, joint 3); N = 100, a common textbook value, moves them by up to 6 %, N ≈ 10
    is usual for a real, noisy loop. The source writes ideal PIDs (eqs 9, 10), so its results are the
    ideal ones. The effort right after a reference step (derivative kick, an impulse for the ideal PID) is set by
    N and dt, not by the source's gains. N = inf: no filter (plain backward difference).

    Anti-windup acts only when the output is limited (default: no limit). Conditional integration (clamping) is
    the default because a reference step's derivative kick saturates the output for a few samples: back-
    calculation unloads that saturation into the integral (ΔI ≈ −kd Δr/Tt) and, with the source's weak integral
    gains, takes tens of seconds to recover. Back-calculation's tracking time Tt defaults to √(Ti Td) with
    Ti = kp/ki, Td = kd/kp (Åström & Hägglund), Ti for a PI.

    The law starts at rest with e_{-1} = 0, like a transfer function with zero initial conditions: a step of the
    reference at k = 0 gives the derivative kick the continuous law has.
    """

    def __init__(self, gains: PidGains, *, n: float = 1000.0, u_min: float = -math.inf,
                 u_max: float = math.inf, anti_windup: str = "conditional", tracking_time: float | None = None):
        if not u_min < u_max:
            raise ValueError(f"need u_min < u_max, got {u_min!r}, {u_max!r}")
        if anti_windup not in ANTI_WINDUP:
            raise ValueError(f"anti_windup must be one of {ANTI_WINDUP}, got {anti_windup!r}")
        self.anti_windup = anti_windup
        self.gains = gains
        self.n = n
        self.filter_time = derivative_filter_time(gains, n)
        self.u_min, self.u_max = float(u_min), float(u_max)
        self.tracking_time = default_tracking_time(gains) if tracking_time is None else float(tracking_time)
        if not self.tracking_time > 0:
            raise ValueError(f"tracking_time must be > 0, got {self.tracking_time!r}")
        self.reset()

    def reset(self) -> None:
        """Back to rest: zero integral, zero filtered derivative, previous error 0."""
        self.integral = 0.0
        self.derivative = 0.0
        self.previous_error = 0.0

    def update(self, error: float, dt: float) -> float:
        """One sample: returns the (limited) command to hold over the next dt."""
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        g = self.gains
        denom = self.filter_time + dt
        self.derivative = (self.filter_time * self.derivative + g.kd * (error - self.previous_error)) / denom
        v = g.kp * error + self.integral + self.derivative
        u = min(max(v, self.u_min), self.u_max)
        increment = g.ki * error
        if self.anti_windup == "conditional" and u != v and (u - v) * increment < 0:
            increment = 0.0  # saturated, and integrating would push further into the limit
        elif self.anti_windup == "back_calculation" and u != v:
            increment += (u - v) / self.tracking_time
        self.integral += dt * increment
        self.previous_error = error
        return u


def default_tracking_time(gains: PidGains) -> float:
    """Åström & Hägglund's Tt = √(Ti Td) (Ti = kp/ki, Td = kd/kp); Ti for a PI; inf without integral action."""
    if gains.ki == 0.0:
        return math.inf
    if gains.kp == 0.0:
        return 1.0 / abs(gains.ki)  # pure I: Ti undefined, track at the integrator's own rate
    ti = abs(gains.kp / gains.ki)
    td = abs(gains.kd / gains.kp)
    return math.sqrt(ti * td) if td > 0 else ti
