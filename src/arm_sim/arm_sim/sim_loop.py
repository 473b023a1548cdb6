"""The simulator's steps without ROS: the plant's state, which command a step takes, and how a step ends.

Lockstep: step k takes the first valid command stamped t_k; a command with any other stamp is stale
(counted, never applied), and so is a malformed one. A command that is not finite is rejected and counted:
the driver never sends one, and it must still not reach the plant. After a step, a diverged state ends the
run (exit 3), a command flagged by the driver's watchdog ends it naming the silent nodes (exit 4), and the
last step ends it (exit 0; in real time the supervisor closes the run a moment later instead).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from arm_common import messages, motor_command
from arm_common.cdr import JointStateData
from arm_common.errors import EXIT_DIVERGED
from arm_common.motor_law import MotorLaw
from arm_sim.divergence import DivergenceCheck
from arm_sim.supervisor import run_summary, watchdog_ended


class UnsupportedCommand(ValueError):
    """`command=policy` for a plant that integrates only held currents."""


class SimLoop:
    def __init__(self, plant, c: dict, log_error: Callable[[str], None] = lambda text: None):
        """`c`: the sim's validated parameters (arm_sim.parameters); `log_error` says why a command was ignored."""
        if c["command"] == "policy" and not plant.supports_policy:
            raise UnsupportedCommand(f"parameter 'command' = 'policy' is invalid for system {c['system']!r}: "
                                     "allowed 'zoh'")
        self.plant, self.Ts, self.policy, self.log_error = plant, c["Ts"], c["command"] == "policy", log_error
        self.ts_ns, self.n_steps = int(round(c["Ts"] * 1e9)), int(round(c["duration"] / c["Ts"]))
        self.divergence = DivergenceCheck(c["divergence_limit"])
        self.k, self.x = 0, plant.initial_state()
        self.counts = {"stale": 0, "retransmits": 0}   # /diagnostics values, in this order

    @property
    def t_ns(self) -> int:
        return self.k * self.ts_ns

    @property
    def over(self) -> bool:
        return self.k >= self.n_steps

    def state_message(self, current=None) -> bytes:
        """/joint_states of the current step; its effort is measured with `current` (zero if None)."""
        current = np.zeros(len(self.plant.motor_names)) if current is None else current
        position, velocity, effort = self.plant.measure(self.x, current)
        return messages.joint_state(self.t_ns, self.plant.joint_names, position, velocity, effort)

    def accepts(self, stamp_ns: int, running: bool = True) -> bool:
        """Lockstep: a command for the current step of a running loop; any other is counted stale."""
        if running and stamp_ns == self.t_ns:
            return True
        self.counts["stale"] += 1
        return False

    def read(self, msg: JointStateData) -> MotorLaw | None:
        """The command's law, or None (counted) when an entry is missing (logged) or it is not finite."""
        try:
            law = motor_command.read_law(msg, self.policy, self.plant.joint_names, self.plant.motor_names)
        except (KeyError, IndexError) as err:
            self.counts["stale"] += 1
            self.log_error(f"malformed command ignored: missing {err}")
            return None
        if np.all(np.isfinite(law.current)):
            return law
        self.counts["rejected_non_finite"] = self.counts.get("rejected_non_finite", 0) + 1
        return None

    def step(self, law: MotorLaw) -> np.ndarray:
        """Integrate the current step under `law`; returns the current applied at its start."""
        applied = law.current_at(self.x, 0.0)
        self.x = self.plant.step(self.x, law)
        self.k += 1
        return applied

    def diverged(self) -> tuple[int, str] | None:
        """The run's end when the state has diverged, else None."""
        if self.divergence.diverged(self.x):
            return EXIT_DIVERGED, self.divergence.describe(self.k * self.Ts)
        return None

    def after_step(self, flagged: list[str], lockstep: bool = True) -> tuple[int, str] | None:
        """The run's end after a step that was not diverged: the watchdog's flag, or (lockstep) the last step."""
        if flagged:
            return watchdog_ended(flagged, (self.k - 1) * self.Ts)
        if lockstep and self.over:
            return 0, "run complete"
        return None

    def final_values(self, code: int, wall_s: float, malformed: dict, realtime: dict) -> dict:
        """The sim's final /diagnostics values: the run's summary, the counts, the malformed messages per
        topic, the real-time figures and the plant's own statistics (the reports read them)."""
        return {**run_summary(self.k, self.t_ns, wall_s, code), **self.counts, **malformed, **realtime,
                **getattr(self.plant, "statistics", lambda: {})()}
