"""Bookkeeping of the simulator's real-time mode (`clock=realtime`): no ROS, unit-tested on its own.

The simulator ticks on the wall clock every Ts. At tick k+1 it integrates step k with the command stamped
t_k if that arrived before the tick, else it keeps executing the last command it applied (a drive holds its
setpoint); then it publishes the state of t_{k+1}. A command's latency is its arrival time minus the
publication time of the state it answers. Classes (iRobot's): on time ≤ 0.2·Ts < late ≤ Ts < too late;
lost: never arrived by the end of the run.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from arm_common.motor_law import MotorLaw

LATE_FRACTION = 0.2
LOOP_TIMING_NAMES = ("latency_s", "tick_late_s", "period_s", "held")   # /arm/loop_timing, one per step


def latency_class(latency_s: float, Ts: float) -> str:
    if latency_s <= LATE_FRACTION * Ts:
        return "on_time"
    return "late" if latency_s <= Ts else "too_late"


@dataclass
class LoopTiming:
    Ts: float
    published: dict = field(default_factory=dict)    # step -> wall time its state was published
    latency: dict = field(default_factory=dict)      # step -> latency of its command (first copy)
    counts: dict = field(default_factory=lambda: {"on_time": 0, "late": 0, "too_late": 0, "held": 0,
                                                  "missed_tick": 0})
    last_tick: float | None = None

    def state_published(self, step: int, wall: float) -> None:
        self.published[step] = wall

    def command_arrived(self, step: int, wall: float, current_step: int) -> bool:
        """Record the arrival; True when it is in time for its step's tick (still the step being filled)."""
        if step in self.latency or step not in self.published:
            return False
        latency = wall - self.published[step]
        self.latency[step] = latency
        self.counts[latency_class(latency, self.Ts)] += 1
        in_time = step == current_step
        if not in_time:
            self.counts["missed_tick"] += 1
        return in_time

    def tick(self, step: int, wall: float, deadline: float, held: bool) -> tuple[float, float, float]:
        """At the tick that ends `step`: (its command's latency or NaN, the tick's lateness, the period)."""
        period = math.nan if self.last_tick is None else wall - self.last_tick
        self.last_tick = wall
        if held:
            self.counts["held"] += 1
        return self.latency.get(step, math.nan), wall - deadline, period

    def summary(self, steps: int) -> dict:
        lat = sorted(self.latency.values())
        out = {f"rt_{k}": v for k, v in self.counts.items()}
        out["rt_lost"] = sum(1 for k in range(steps) if k not in self.latency)
        if lat:
            out.update(rt_latency_median_s=f"{lat[len(lat) // 2]:.6g}",
                       rt_latency_p99_s=f"{lat[int(0.99 * len(lat))]:.6g}",   # 0.99 n < n: an index
                       rt_latency_max_s=f"{lat[-1]:.6g}")
        return out


class RealtimeLoop:
    """The command slot of the step being filled, the law the drive goes on executing, and the timing.

    A tick without a new command in time holds the last applied law (zero current before any): a policy
    law's reference moves on by its rate over the step, as a drive executing the old law would do.
    """

    def __init__(self, Ts: float, n_motors: int):
        self.Ts, self.n_motors = Ts, n_motors
        self.timing = LoopTiming(Ts)
        self.next: tuple[MotorLaw, tuple[str, ...]] | None = None   # the step's command and the nodes it flags
        self.held: MotorLaw | None = None                     # the last law applied

    def command(self, step: int, law: MotorLaw, flagged: tuple[str, ...], wall: float, current_step: int) -> bool:
        """A command arrived: True when it is the first in time for the current step's tick (it is queued);
        False: stale (late, a second copy, or not for a published step)."""
        if not self.timing.command_arrived(step, wall, current_step) or self.next is not None:
            return False
        self.next = (law, flagged)
        return True

    def tick(self, step: int, wall: float, deadline: float) -> tuple[MotorLaw, tuple[str, ...], list[float]]:
        """The tick that ends `step`: the law to integrate it with, the nodes its watchdog flags name, and
        the /arm/loop_timing values (LOOP_TIMING_NAMES)."""
        held = self.next is None
        if held:
            law = self.held if self.held is not None else MotorLaw(current=np.zeros(self.n_motors))
            flagged = ()
            if law.has_feedback:
                law = replace(law, reference=law.reference + law.reference_rate * self.Ts)
        else:
            law, flagged = self.next
        latency, lateness, period = self.timing.tick(step, wall, deadline, held)
        self.next, self.held = None, law
        return law, flagged, [latency, lateness, period, float(held)]
