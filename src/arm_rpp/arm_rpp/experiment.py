"""Offline twin of the rpp step experiment (docs/rpp.md): one joint, one controller, plain numpy.

Per sample k (t_k = k dt): read the joint's state and position, compute u_k, hold it over [t_k, t_k + dt)
with the plant's exact zero-order-hold step — the digital loop the ROS run executes in lockstep. The controllers
are the objects of ``arm_rpp.controller`` (the node's), each by default on the model the source designed
it on (``DESIGN_MODEL``; the two model sets of the source disagree, see ``arm_rpp.model``):

- ``pid_parallel``: eq 9 as printed with Table 2, ``pid_interactive``: eq 10 as printed with Table 2 (the source
  uses the same gains in both forms); ``pid_textbook_parallel`` / ``pid_textbook_series`` for comparison. All on
  the transfer functions G1-G3, as ``DiscretePid`` with its default derivative filter and no output limit.
- ``lqr``: the published k on the printed state-space model, tracking the reference as u = u_r − k (x − x_r).

The joints are decoupled, so a joint run alone here gives, bit for bit, that joint of the three-joint stack.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from arm_analysis.step_metrics import StepMetrics, step_metrics
from arm_rpp.controller import DESIGN_MODEL, joint_controller
from arm_rpp.model import JOINT_NAMES, RppParams, RppPlant

STEP_REFERENCE = 10.0  # the source's "step of 10"

# A control law of one joint: (reference, joint state, joint position, dt) → command.
Law = Callable[[float, np.ndarray, float, float], float]


def joint_name(joint) -> str:
    """'joint1'..'joint3' from a name or the source's number 1..3."""
    if isinstance(joint, str) and joint in JOINT_NAMES:
        return joint
    if isinstance(joint, (int, np.integer)) and 1 <= int(joint) <= 3:
        return JOINT_NAMES[int(joint) - 1]
    raise ValueError(f"joint must be one of {JOINT_NAMES} or 1..3, got {joint!r}")


def make_law(joint, controller: str, **options) -> Law:
    """The source's controller `controller` for `joint` as a law; options go to
    ``arm_rpp.controller.joint_controller``."""
    c = joint_controller(joint_name(joint), controller, **options)
    return lambda r, x, y, dt: c.command(r, x, dt)


def simulate_step(joint, controller: str | Law, duration: float, dt: float, *,
                  reference: float = STEP_REFERENCE, model: str | None = None, **options):
    """Closed loop of one joint for a step `reference` at t = 0, from rest.

    joint: 'joint1'..'joint3' or 1..3; controller: a name of ``CONTROLLERS`` or a ``Law``; model: the plant's
    model set (default: the controller's design model, or "transfer_function" for a custom law); options: the
    controller's (``arm_rpp.controller.joint_controller``).
    Returns (t, y, u), arrays of round(duration/dt) + 1 samples; u[k] is held over [t[k], t[k] + dt).
    """
    name = joint_name(joint)
    if not (duration > 0 and dt > 0):
        raise ValueError(f"duration and dt must be > 0, got {duration!r}, {dt!r}")
    law = controller if callable(controller) else make_law(name, controller, **options)
    if model is None:
        model = "transfer_function" if callable(controller) else DESIGN_MODEL[controller]
    plant = RppPlant(RppParams(model=model))
    j = JOINT_NAMES.index(name)
    sl = plant.joint_slice(j)

    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    y, u = np.empty(n), np.empty(n)
    x = plant.initial_state()
    command = np.zeros(plant.n_inputs)  # the other joints stay at rest
    for k in range(n):
        y[k] = plant.output(x)[j]
        u[k] = law(reference, x[sl], y[k], dt)
        command[j] = u[k]
        x = plant.step(x, command, dt)
    return t, y, u


def step_table(duration: float = 60.0, dt: float = 1e-3,
               controllers=("pid_parallel", "pid_interactive", "lqr")) -> dict[tuple[str, str], StepMetrics]:
    """Step metrics (target = the reference) of each joint under each controller."""
    table = {}
    for name in JOINT_NAMES:
        for controller in controllers:
            t, y, u = simulate_step(name, controller, duration, dt)
            table[(name, controller)] = step_metrics(t, y, u, target=STEP_REFERENCE)
    return table


def format_step_table(table: dict[tuple[str, str], StepMetrics]) -> str:
    """Markdown table of ``step_table``."""
    lines = ["| joint | controller | overshoot % | rise 10-90 % [s] | settling 2 % [s] | peak abs u | RMS u |",
             "|---|---|---|---|---|---|---|"]
    for (name, controller), m in table.items():
        lines.append(f"| {name} | {controller} | {m.overshoot_pct:.2f} | {m.rise_time:.3f} | "
                     f"{m.settling_time:.3f} | {m.peak_abs_u:.4g} | {m.rms_u:.4g} |")
    return "\n".join(lines)
