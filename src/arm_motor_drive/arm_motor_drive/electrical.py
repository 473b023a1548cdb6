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
and τ = L_a/R_a, and so are ∫i and ∫i² (mean current, supply energy ∫V·i, copper loss ∫R_a·i²). The motor's
shaft speed ω is held over the control period: the driver reads it from the step's /joint_states
(`arm_motor_drive.motors`). Each motor has its own armature (R_a, L_a, k_b) and its own loop; the motors share
no electrical state.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from arm_motor_drive.motors import per_motor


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
    """The drives of the motors, one `ArmatureDrive` each (in `motors` order), stepped one control period at a
    time; each motor's loop is its own (the motors share no electrical state)."""

    def __init__(self, drives, period: float):
        self.drives = tuple(drives)
        self.n = [d.sub_periods(period) for d in self.drives]
        self.period = period
        m = len(self.drives)
        self.current = np.zeros(m)      # armature currents [A]
        self.integrator = np.zeros(m)   # PI integrator [V]

    def run(self, i_ref, omega) -> PeriodResult:
        """One control period: per motor the reference i_ref [A], its shaft speed omega [rad/s] held."""
        i_ref = np.asarray(i_ref, dtype=float)
        omega = np.asarray(omega, dtype=float)
        m = len(self.drives)
        charge, square, work, volt_time, saturated, copper = (np.zeros(m) for _ in range(6))
        for j, d in enumerate(self.drives):
            charge[j], square[j], work[j], volt_time[j], saturated[j] = self._motor_period(j, d, i_ref[j],
                                                                                           d.k_b * omega[j])
            copper[j] = d.R_a * square[j]
        T = self.period
        return PeriodResult(i_ref=i_ref.copy(), i_mean=charge / T, i_end=self.current.copy(),
                            v_mean=volt_time / T, v_saturated_s=saturated, energy_j=work, copper_j=copper)

    def _motor_period(self, j: int, d: ArmatureDrive, i_ref: float, emf: float):
        """Motor j over the control period, PWM period by PWM period: (∫i, ∫i², ∫V·i, ∫V, time saturated)."""
        h = self.period / self.n[j]
        kp, ki = d.gains
        # Python floats through the loop (numpy's scalars cost several times as much; the same IEEE doubles).
        i, integrator, i_ref, emf = float(self.current[j]), float(self.integrator[j]), float(i_ref), float(emf)
        charge = square = work = volt_time = saturated = 0.0
        for _ in range(self.n[j]):
            error = i_ref - i
            wanted = kp * error + integrator + emf
            v = min(max(wanted, -d.V_s), d.V_s)
            if v != wanted:
                saturated += h
            if v == wanted or (wanted > v) != (error > 0):
                integrator += ki * h * error
            for volts, s in pieces(v, h, d):
                if s <= 0:
                    continue
                i, q, q2 = segment(i, volts, emf, s, d)
                charge += q
                square += q2
                work += volts * q
            volt_time += v * h
        self.current[j], self.integrator[j] = i, integrator
        return charge, square, work, volt_time, saturated


def pieces(v: float, h: float, d: ArmatureDrive) -> tuple:
    """The bridge's constant-voltage pieces over one PWM period of mean voltage v: (volts, duration) pairs.

    Centre-aligned switching: the sample at the period's start sits mid-pulse, where the triangular ripple
    crosses its mean (edge-aligned sampling would bias the loop)."""
    if not d.switching:
        return ((v, h),)
    duty = (1 + v / d.V_s) / 2
    return ((-d.V_s, (1 - duty) * h / 2), (d.V_s, duty * h), (-d.V_s, (1 - duty) * h / 2))


def drive_from_config(c: dict) -> ElectricalDrive | None:
    """The drive of a `current_driver` configuration (its parameter names); None for mode=ideal. Each motor gets
    its own R_a, L_a and k_b (`arm_motor_drive.motors.per_motor`); V_s, the PWM and the bandwidth are shared."""
    if c["mode"] == "ideal":
        return None
    drives = [ArmatureDrive(R_a, L_a, k_b, c["V_s"], c["pwm_hz"], c["bandwidth_hz"],
                            switching=c["mode"] == "switching")
              for R_a, L_a, k_b in zip(*(per_motor(c, name).tolist() for name in ("R_a", "L_a", "k_b")))]
    return ElectricalDrive(drives, c["Ts"])
