"""The stack without middleware: one lockstep loop, the sim's plant and a system's step law, plain numpy.

Each step k does what the distributed stack does between two /joint_states: the nodes see the measurement of
x(t_k) (`plant.measure`, with the current applied over the previous step as effort), answer with the law to
execute over [t_k, t_k+1) (`step_law`, built by each system from the same core objects its nodes use), and the
plant integrates it. Every node only moves IEEE doubles through CDR, so a lockstep recording equals this run
bit for bit: the oracle of the integration tests and the numpy floor of the benchmarks.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_sim.divergence import DivergenceCheck


# [s]: an analysis runs a twin beside a run of at most this long: the twin keeps every step (flex2: 0.5 kB, so
# 150 MB for 300 s at 1 kHz); a longer run's report says it has none.
LONGEST_TWIN_S = 300.0


def no_twin_note(duration: float) -> str:
    """The sentence a report gives when a run of `duration` [s] is too long for a twin beside it, or ""."""
    if duration <= LONGEST_TWIN_S:
        return ""
    return (f"No twin beside it: the run's {duration:g} s are longer than the {LONGEST_TWIN_S:g} s a twin is run "
            "for (it holds every step in memory).")


@dataclass(frozen=True)
class Measurement:
    """What /joint_states of step k carries: its stamp and the plant's measured arrays."""
    k: int
    t_ns: int
    names: tuple
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


# The nodes' answer to one /joint_states: the law the plant executes over that step.
StepLaw = Callable[[Measurement], MotorLaw]


@dataclass
class TwinRun:
    t: np.ndarray            # (m,) stamps of the states [s]
    x: np.ndarray            # (m, n) plant states
    current: np.ndarray      # (m - 1, n_motors) the current at each step's start [A]
    diverged_at: float | None
    extra: dict = field(default_factory=dict)   # what a system adds (flex2: x_ref; rrr: the trajectory)


def run_lockstep(plant, step_law: StepLaw, Ts: float, duration: float,
                 divergence: DivergenceCheck | None = None) -> TwinRun:
    """Run `plant` under `step_law` for round(duration / Ts) steps, or until the divergence check trips."""
    ts_ns = int(round(Ts * 1e9))
    n = int(round(duration / Ts))
    x = plant.initial_state()
    applied = np.zeros(len(plant.motor_names))
    xs, currents = [x], []
    diverged = None
    for k in range(n):
        position, velocity, effort = plant.measure(x, applied)
        law = step_law(Measurement(k, k * ts_ns, plant.joint_names, position, velocity, effort))
        applied = law.current_at(x, 0.0)
        currents.append(applied)
        x = plant.step(x, law)
        xs.append(x)
        if divergence is not None and divergence.diverged(x):
            diverged = (k + 1) * Ts
            break
    m = len(xs)
    return TwinRun(np.arange(m) * ts_ns * 1e-9, np.array(xs), np.array(currents).reshape(m - 1, -1), diverged)
