"""One step of the current driver without ROS: its law, then (mode=electrical|switching) the armature drive.

What reaches the motors is the composed law itself (ideal), or the armature's mean current over the step
with the law's current limit; /arm/drive then gets, per motor, the PERIOD_QUANTITIES of the step. The node
and the flex2 twin both call `DriverStep`, so the stack and the twin compute the same doubles in the same
order.
"""
from __future__ import annotations

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_motor_drive.driver import CurrentDriver, driver_from_config
from arm_motor_drive.electrical import PERIOD_QUANTITIES, ElectricalDrive, drive_from_config
from arm_motor_drive.motors import MotorSpeeds, speeds_from_config

# The driver's inputs besides the state, and their topics.
INPUT_TOPICS = {"feedback": "/arm/current/feedback", "feedforward": "/arm/current/feedforward"}


class DriverStep:
    def __init__(self, driver: CurrentDriver, drive: ElectricalDrive | None, Ts: float, speeds: MotorSpeeds):
        self.driver, self.drive, self.Ts = driver, drive, Ts
        self.speeds = speeds    # which state joint turns each motor (the back-EMF's ω = N v)
        self.n_motors = driver.config.n_motors
        self.steps = 0                  # steps answered by the law (the watchdog's safe commands apart)
        self.reported_rejections = 0

    @classmethod
    def from_config(cls, c: dict) -> "DriverStep":
        """From a `current_driver` configuration. ValueError: an electrical drive with a policy law (the law
        runs continuously inside the sim, where no sampled drive can sit), or a drive that cannot be built (a
        per-motor array without one value per motor)."""
        if c["mode"] != "ideal" and c["command"] != "zoh":
            raise ValueError(f"parameter 'mode' = {c['mode']!r} is invalid with command={c['command']!r}: allowed "
                             "'ideal' (the electrical drive samples at the PWM rate; a policy law is executed "
                             "continuously by the simulator)")
        return cls(driver_from_config(c), drive_from_config(c), c["Ts"], speeds_from_config(c))

    @property
    def counters(self):
        return self.driver.counters

    def compose(self, feedback: MotorLaw | None, feedforward, omega) -> tuple[MotorLaw, np.ndarray | None]:
        """(what reaches the motors, the /arm/drive values or None) for a step's inputs; `omega`: the motor
        velocities of the step's state (None: not read, in ideal mode)."""
        self.steps += 1
        return self.through_drive(self.driver.compose(feedback, feedforward, self.Ts), omega)

    def safe(self, watchdog_command: str, omega) -> tuple[MotorLaw, np.ndarray | None]:
        """The watchdog's safe command (zero, or the held current) through the drive; counted."""
        out = self.through_drive(self.driver.watchdog_law(watchdog_command), omega)
        self.counters.add("watchdog")
        return out

    def malformed_input(self, name: str):
        """The value a malformed input stands for: NaN, which the driver's law then rejects."""
        nan = [float("nan")] * self.n_motors
        return MotorLaw(current=nan) if name == "feedback" else nan

    def report_due(self, every: int) -> tuple[bool, str] | None:
        """After an answered step, what /diagnostics says: (True, the reason) when a rejection was counted
        since the last report, (False, "ok") every `every` steps, else None."""
        rejected = self.counters["rejected"]
        new, self.reported_rejections = rejected != self.reported_rejections, rejected
        if new:
            return True, self.driver.last_reject_reason
        return (False, "ok") if self.steps % every == 0 else None

    def through_drive(self, law: MotorLaw, omega) -> tuple[MotorLaw, np.ndarray | None]:
        """What reaches the motors: the law itself (ideal), or the armature's mean current over the step."""
        if self.drive is None:
            return law, None
        r = self.drive.run(law.current, np.zeros(self.n_motors) if omega is None else omega)
        values = np.concatenate([getattr(r, q) for q in PERIOD_QUANTITIES])
        if np.any(r.v_saturated_s > 0):
            self.counters.add("voltage_saturated_steps")
        return MotorLaw(current=r.i_mean, current_limit=law.current_limit), values


def drive_names(motors) -> list[str]:
    """The /arm/drive entries: ``<quantity>/<motor>`` for every PERIOD_QUANTITIES, motor by motor."""
    return [f"{q}/{m}" for q in PERIOD_QUANTITIES for m in motors]
