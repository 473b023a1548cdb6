"""A DC motor's armature fed by a four-quadrant chopper under a digital PI current loop (flex2 source, eq 2.1).

    L_a di/dt = V − R_a i − k_b ω

The current loop samples the armature current once per PWM period h = 1/f_pwm and sets the bridge voltage
for that period. Its PI is designed by pole-zero cancellation for a bandwidth ω_c = 2π·bandwidth_hz:
K_p = L_a ω_c, K_i = R_a ω_c, with the back-EMF k_b ω compensated, so the averaged loop is
i/i* = ω_c/(s + ω_c). The voltage is limited to the supply, |V| ≤ V_s; the integrator is clamped while the
voltage saturates in the direction of the error (anti-windup).

- averaged: the bridge delivers the period's mean voltage V;
- switching: bipolar centre-aligned PWM, −V_s, +V_s for d·h, −V_s (d = (1 + V/V_s)/2): the same mean
  voltage with the real current ripple.

Each constant-voltage segment is integrated exactly, i(s) = i∞ + (i0 − i∞)·e^(−s/τ) with i∞ = (V − k_b ω)/R_a
and τ = L_a/R_a, and so are ∫i and ∫i² (mean current, supply energy ∫V·i, copper loss ∫R_a·i²). The motor
velocity ω is held over the control period: the drive reads it from the step's /joint_states.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class ArmatureDrive:
    R_a: float              # armature resistance [Ω]
    L_a: float              # armature inductance [H]
    k_b: float              # back-EMF constant [V·s/rad] (= k_t in SI)
    V_s: float              # supply voltage of the bridge [V]
    pwm_hz: float           # PWM (and current-loop sampling) frequency [Hz]
    bandwidth_hz: float     # current-loop bandwidth [Hz]
    switching: bool = False

    def __post_init__(self):
        if self.bandwidth_hz > self.pwm_hz / 4:
            raise ValueError(f"parameter 'bandwidth_hz' = {self.bandwidth_hz!r} is invalid: allowed at most "
                             f"pwm_hz/4 = {self.pwm_hz / 4:g} Hz (a loop sampled at the PWM rate)")

    @property
    def gains(self) -> tuple[float, float]:
        w = 2 * math.pi * self.bandwidth_hz
        return self.L_a * w, self.R_a * w

    def sub_periods(self, period: float) -> int:
        n = round(period * self.pwm_hz)
        if n < 1 or abs(period * self.pwm_hz - n) > 1e-6 * max(n, 1):
            raise ValueError(f"parameter 'pwm_hz' = {self.pwm_hz!r} is invalid: allowed a multiple of 1/Ts = "
                             f"{1 / period:g} Hz (whole PWM periods per control period)")
        return n


@dataclass(frozen=True)
class PeriodResult:
    """One control period of the drive, per motor."""
    i_ref: np.ndarray          # commanded current [A]
    i_mean: np.ndarray         # mean armature current over the period [A] (what the motor's torque sees)
    i_end: np.ndarray          # armature current at the period's end [A]
    v_mean: np.ndarray         # mean bridge voltage [V]
    v_saturated_s: np.ndarray  # time the loop asked for more than the supply gives [s]
    energy_j: np.ndarray       # energy drawn from the supply, ∫V·i dt (negative: regenerated) [J]
    copper_j: np.ndarray       # armature copper loss ∫R_a·i² dt [J]


# What /arm/drive carries per motor, in this order (``<quantity>/<motor>``).
PERIOD_QUANTITIES = tuple(f.name for f in fields(PeriodResult))


def segment(i0, v, emf, s, drive: ArmatureDrive):
    """Constant voltage v over a time s: (i(s), ∫i, ∫i²), exact."""
    tau = drive.L_a / drive.R_a
    i_inf = (v - emf) / drive.R_a
    a = math.exp(-s / tau)
    d = i0 - i_inf
    integral = i_inf * s + d * tau * (1 - a)
    square = i_inf * i_inf * s + 2 * i_inf * d * tau * (1 - a) + d * d * tau / 2 * (1 - a * a)
    return i_inf + d * a, integral, square


class ElectricalDrive:
    """The drives of `n_motors` motors, stepped one control period at a time."""

    def __init__(self, drive: ArmatureDrive, n_motors: int, period: float):
        self.drive = drive
        self.n = drive.sub_periods(period)
        self.h = period / self.n
        self.period = period
        self.current = np.zeros(n_motors)      # armature currents [A]
        self.integrator = np.zeros(n_motors)   # PI integrator [V]

    def run(self, i_ref, omega) -> PeriodResult:
        d, h = self.drive, self.h
        kp, ki = d.gains
        i_ref = np.asarray(i_ref, dtype=float)
        emf = d.k_b * np.asarray(omega, dtype=float)
        m = len(self.current)
        charge, square, work, volt_time, saturated = (np.zeros(m) for _ in range(5))
        for _ in range(self.n):
            for j in range(m):
                error = i_ref[j] - self.current[j]
                wanted = kp * error + self.integrator[j] + emf[j]
                v = min(max(wanted, -d.V_s), d.V_s)
                if v != wanted:
                    saturated[j] += h
                if v == wanted or (wanted > v) != (error > 0):
                    self.integrator[j] += ki * h * error
                if d.switching:
                    # Centre-aligned: the sample at the period's start sits mid-pulse, where the
                    # triangular ripple crosses its mean (edge-aligned sampling would bias the loop).
                    duty = (1 + v / d.V_s) / 2
                    pieces = ((-d.V_s, (1 - duty) * h / 2), (d.V_s, duty * h), (-d.V_s, (1 - duty) * h / 2))
                else:
                    pieces = ((v, h),)
                for volts, s in pieces:
                    if s <= 0:
                        continue
                    self.current[j], q, q2 = segment(self.current[j], volts, emf[j], s, d)
                    charge[j] += q
                    square[j] += q2
                    work[j] += volts * q
                volt_time[j] += v * h
        T = self.period
        return PeriodResult(i_ref=i_ref.copy(), i_mean=charge / T, i_end=self.current.copy(),
                            v_mean=volt_time / T, v_saturated_s=saturated, energy_j=work,
                            copper_j=d.R_a * square)


def drive_from_config(c: dict, n_motors: int) -> ElectricalDrive | None:
    """The drive of a `current_driver` configuration (its parameter names); None for mode=ideal."""
    if c["mode"] == "ideal":
        return None
    drive = ArmatureDrive(c["R_a"], c["L_a"], c["k_b"], c["V_s"], c["pwm_hz"], c["bandwidth_hz"],
                          switching=c["mode"] == "switching")
    return ElectricalDrive(drive, n_motors, c["Ts"])
