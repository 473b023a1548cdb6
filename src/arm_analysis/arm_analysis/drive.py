"""What the electrical drive did in a run, from the /arm/drive series of its recording (mode=electrical or
switching): current tracking, voltage and current saturation, electrical power and energy."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arm_analysis import report_writer
from arm_analysis.recording import Series
from arm_motor_drive.electrical import PERIOD_QUANTITIES
from arm_motor_drive.parameters import drive_settings


@dataclass
class DriveTrace:
    t: np.ndarray          # s, the step each row belongs to
    motors: list[str]
    values: dict           # quantity -> (n, n_motors)


def drive_trace(drive: Series, t_end_ns: int) -> DriveTrace | None:
    """The labelled /arm/drive series (``<quantity>/<motor>``, values in effort) for the steps the plant ran
    (stamped before t_end_ns: the driver also answers the final state, which starts no step)."""
    if not len(drive):
        return None
    rows = drive.stamps_ns < t_end_ns
    motors = [n.split("/", 1)[1] for n in drive.names if n.startswith("i_ref/")]
    values = {q: drive.columns("effort", [f"{q}/{m}" for m in motors])[rows] for q in PERIOD_QUANTITIES}
    return DriveTrace(drive.t[rows], motors, values)


def drive_report(trace: DriveTrace, Ts: float, current_limit: float) -> dict:
    """Per motor: current tracking error, time at the supply's and the current limit, power and energy."""
    totals = DriveTotals(Ts, current_limit)
    totals.add(trace)
    return totals.report()


class DriveTotals:
    """drive_report's figures gathered trace by trace (the stretches of a long run), in a few numbers per motor:
    sums and extremes. With one trace they are numpy's over it, to the last digit; over several, a sum of
    partial sums, equal to the whole run's within the rounding of a sum."""

    SUMS = ("error_sq", "v_saturated_s", "at_limit", "drawn", "regenerated", "copper")
    PEAKS = ("error_max", "voltage", "power")

    def __init__(self, Ts: float, current_limit: float):
        self.Ts, self.current_limit = Ts, current_limit
        self.motors: list[str] = []
        self.steps = 0
        self.sums: dict = {}
        self.peaks: dict = {}

    def add(self, trace: DriveTrace) -> None:
        if not len(trace.t):
            return
        v = trace.values
        error = v["i_mean"] - v["i_ref"]
        at_limit = (np.abs(v["i_ref"]) >= self.current_limit if np.isfinite(self.current_limit)
                    else np.zeros_like(error, bool))
        sums = {"error_sq": np.sum(error ** 2, axis=0), "v_saturated_s": np.sum(v["v_saturated_s"], axis=0),
                "at_limit": np.sum(at_limit, axis=0), "drawn": np.sum(np.clip(v["energy_j"], 0, None), axis=0),
                "regenerated": -np.sum(np.clip(v["energy_j"], None, 0), axis=0),
                "copper": np.sum(v["copper_j"], axis=0)}
        peaks = {"error_max": np.max(np.abs(error), axis=0), "voltage": np.max(np.abs(v["v_mean"]), axis=0),
                 "power": np.max(v["energy_j"] / self.Ts, axis=0)}   # a step's mean electrical power
        first = not self.steps
        self.motors = trace.motors
        self.steps += len(trace.t)
        self.sums = sums if first else {k: self.sums[k] + sums[k] for k in self.SUMS}
        self.peaks = peaks if first else {k: np.maximum(self.peaks[k], peaks[k]) for k in self.PEAKS}

    def report(self) -> dict:
        per_motor = lambda a: [float(x) for x in a]      # noqa: E731
        s, p = self.sums, self.peaks
        return {
            "motors": self.motors,
            "tracking_error_rms_A": per_motor(np.sqrt(s["error_sq"] / self.steps)),
            "tracking_error_max_A": per_motor(p["error_max"]),
            "voltage_saturated_s": per_motor(s["v_saturated_s"]),
            "current_limited_s": per_motor(s["at_limit"] * self.Ts),
            "peak_voltage_V": per_motor(p["voltage"]),
            "peak_power_W": per_motor(p["power"]),
            "energy_drawn_J": per_motor(s["drawn"]),
            "energy_regenerated_J": per_motor(s["regenerated"]),
            "copper_loss_J": per_motor(s["copper"]),
            "steps": int(self.steps),
        }


def markdown(drive: dict, settings: dict, k_t: float) -> str:
    """The drive's table; `k_t`: the motors' torque constant (the back-EMF constant's default)."""
    d = drive_settings(settings, k_t)
    rows = [f"Electrical drive (`{d['mode']}`): R_a = {d['R_a']:g} Ω, L_a = {d['L_a']:g} H, "
            f"k_b = {d['k_b']:g} V·s/rad, V_s = {d['V_s']:g} V, PWM {d['pwm_hz']:g} Hz, "
            f"current-loop bandwidth {d['bandwidth_hz']:g} Hz.", "",
            "| | " + " | ".join(drive["motors"]) + " |", "|---|" + "---|" * len(drive["motors"])]
    labels = [("tracking_error_rms_A", "current tracking error, RMS [A]"),
              ("tracking_error_max_A", "current tracking error, max [A]"),
              ("voltage_saturated_s", "time at the supply voltage [s]"),
              ("current_limited_s", "time at the current limit [s]"),
              ("peak_voltage_V", "peak mean voltage [V]"), ("peak_power_W", "peak electrical power [W]"),
              ("energy_drawn_J", "energy drawn [J]"), ("energy_regenerated_J", "energy regenerated [J]"),
              ("copper_loss_J", "copper loss [J]")]
    for key, label in labels:
        rows.append(f"| {label} | " + " | ".join(f"{x:.4g}" for x in drive[key]) + " |")
    return "\n".join(rows)


def plot(trace: DriveTrace, Ts: float, title: str, path, data: dict | None = None,
         errors: dict | None = None) -> None:
    """Commanded against delivered current, the bridge voltage, the electrical power per motor, and
    `errors` ({label: (t, e)}: the arm's errors with this drive and with the ideal current source)."""
    v = trace.values
    fig = report_writer.figure(figsize=(8, 10 if errors else 8))
    axes = fig.subplots(4 if errors else 3, 1, sharex=True)
    for m, motor in enumerate(trace.motors):
        axes[0].plot(trace.t, v["i_ref"][:, m], label=f"i_ref {motor}")
        axes[0].plot(trace.t, v["i_mean"][:, m], "--", label=f"i {motor}")
        axes[1].plot(trace.t, v["v_mean"][:, m], label=f"V {motor}")
        axes[2].plot(trace.t, v["energy_j"][:, m] / Ts, label=f"P {motor}")
    for label, (t, e) in (errors or {}).items():
        axes[3].plot(t, e, "--" if "ideal" in label else "-", label=label)
    for ax, unit in zip(axes, ("current [A]", "voltage [V]", "power [W]", "error [rad]")):
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
        report_writer.legend_beside(ax)
    axes[0].set_title(f"{title}: electrical drive")
    axes[-1].set_xlabel("t [s]")
    report_writer.save_figure(fig, path, data)
