"""The current driver's law: compose the active commands of a step, reject bad ones, limit the result.

zoh:    U = sat(U_fb + U_ff)                      one current per motor, held over the step
policy: law = (U_fb,held + U_ff, K, x̃, dx̃/dt)     executed over the step by the drive (the simulator)

A command is rejected when any value is NaN/inf or its magnitude exceeds `reject_above` (a sanity bound,
far beyond any current limit: a corrupt command, not a large one). A rejected command never reaches the
plant: the driver sends its safe command instead (`hold`: the last accepted one; `zero`), counts the
rejection and says so on /diagnostics. Saturation and the slew limit (`slew_rate`, zoh only) are applied to
accepted commands and counted as well; motor j saturates at min(current_limit, motor_current_limit_j).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_common.parameters import Counters
from arm_motor_drive.motors import motor_names, per_motor


@dataclass
class DriverConfig:
    n_motors: int = 2
    current_limit: float = math.inf    # A, every motor's (the law carries it to the plant)
    motor_current_limit: np.ndarray | None = None   # A, per motor besides current_limit (None: none)
    slew_rate: float = math.inf        # A/s (zoh)
    reject_above: float = 1e9          # A
    on_reject: str = "hold"


@dataclass
class CurrentDriver:
    config: DriverConfig
    counters: Counters = field(default_factory=Counters)
    _last: MotorLaw | None = None
    last_reject_reason: str = ""

    def _bad(self, name: str, values) -> str:
        arr = np.asarray(values, dtype=float)
        largest = float(np.abs(arr).max()) if arr.size else 0.0   # NaN propagates
        if largest < math.inf and largest <= self.config.reject_above:   # NaN fails both: checked below
            return ""
        if not np.all(np.isfinite(arr)):
            return f"{name} has a non-finite value {arr.tolist()}"
        if np.max(np.abs(arr), initial=0.0) > self.config.reject_above:
            return f"{name} magnitude {np.max(np.abs(arr)):.4g} exceeds reject_above={self.config.reject_above:g}"
        return ""

    def safe_law(self) -> MotorLaw:
        if self.config.on_reject == "hold" and self._last is not None:
            return self._last
        return MotorLaw(current=np.zeros(self.config.n_motors), current_limit=self.config.current_limit)

    def watchdog_law(self, mode: str) -> MotorLaw:
        """The safe command when an input went silent: zero current, or the last held current without its
        feedback part (a drive holding its output while the supervisor is gone)."""
        if mode == "hold" and self._last is not None:
            return MotorLaw(current=self._last.current, current_limit=self.config.current_limit)
        return MotorLaw(current=np.zeros(self.config.n_motors), current_limit=self.config.current_limit)

    def _reject(self, reason: str) -> MotorLaw:
        self.counters.add("rejected")
        self.last_reject_reason = reason
        return self.safe_law()

    def compose(self, feedback: MotorLaw | None, feedforward: np.ndarray | None, dt: float) -> MotorLaw:
        """The law to send to the plant for this step from the active inputs (None: input not active)."""
        parts = {"feedback.current": None if feedback is None else feedback.current,
                 "feedforward.current": feedforward}
        if feedback is not None and feedback.gain is not None:
            parts.update({"feedback.gain": feedback.gain, "feedback.reference": feedback.reference,
                          "feedback.reference_rate": feedback.reference_rate})
        given = [np.ravel(v) for v in parts.values() if v is not None]
        # All parts at once (flattened; concatenate's keywords cost as much as the join); the reason from the
        # first bad one.
        if given and self._bad("", np.concatenate(given)):
            for name, values in parts.items():
                reason = "" if values is None else self._bad(name, values)
                if reason:
                    return self._reject(reason)
        current = np.zeros(self.config.n_motors)
        if feedback is not None:
            current = current + feedback.current
        if feedforward is not None:
            current = current + np.asarray(feedforward, dtype=float)
        limit = self.config.current_limit
        if feedback is not None and feedback.gain is not None:
            law = MotorLaw(current=current, gain=feedback.gain, reference=feedback.reference,
                           reference_rate=feedback.reference_rate, current_limit=limit)
        else:
            law = MotorLaw(current=self._limit(current, dt), current_limit=limit)
        self._last = law
        return law

    def _limit(self, current: np.ndarray, dt: float) -> np.ndarray:
        if math.isfinite(self.config.slew_rate) and self._last is not None and self._last.gain is None:
            step = self.config.slew_rate * dt
            slewed = np.clip(current, self._last.current - step, self._last.current + step)
            if np.any(slewed != current):
                self.counters.add("slew_limited")
            current = slewed
        return self._saturate(current)

    def _saturate(self, current: np.ndarray) -> np.ndarray:
        """|i_j| ≤ min(current_limit, motor_current_limit_j), counted when it acts."""
        bound = self.config.current_limit
        if self.config.motor_current_limit is not None:
            bound = np.minimum(bound, self.config.motor_current_limit)
        elif not math.isfinite(bound):   # the common case without a limit: no clip to pay for
            return current
        limited = np.clip(current, -bound, bound)
        if np.any(limited != current):
            self.counters.add("saturated")
        return limited


def driver_from_config(c: dict) -> CurrentDriver:
    """The driver law of a `current_driver` configuration (its parameter names). ValueError: a per-motor limit
    that does not hold one value per motor."""
    motor_limit = per_motor(c, "current_limit") if len(c["motor_current_limit"]) else None
    return CurrentDriver(DriverConfig(n_motors=len(motor_names(c)), current_limit=c["current_limit"],
                                      motor_current_limit=motor_limit, slew_rate=c["slew_rate"],
                                      reject_above=c["reject_above"], on_reject=c["on_reject"]))
