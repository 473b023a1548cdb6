"""flex2's parts of arm_control's generic nodes (`ControlDesign`): its reference, its LQR-PID design and its
gravity feedforward, each from the node's parameters."""
from __future__ import annotations

import numpy as np

from arm_control.control_design import ControlDesign
from arm_control.lqr_pid import LqrPid
from arm_flex2 import gains
from arm_flex2.control_parameters import FEEDFORWARD_PARAMETERS, LQR_PID_PARAMETERS, REFERENCE_PARAMETERS
from arm_flex2.feedforward import feedforward_current
from arm_flex2.model import JOINT_NAMES, MOTOR_NAMES, Flex2Params
from arm_flex2.references import reference

# The parameters that hold each LQR design's weights (diagonals of Q and R).
DESIGN_WEIGHTS = {"lqr": ("lqr_Q", "lqr_R"), "dlqr": ("dlqr_Q", "dlqr_R")}


def law_from_config(c: dict) -> tuple[LqrPid, dict]:
    """The law of an `lqr_pid` configuration and its design record (K, K_i, Q, R, mode: what the run used).

    ValueError when the gains and the integral action do not fit (the published K_i belongs to the published K)."""
    params = Flex2Params.from_config(c)
    Q = R = None
    if c["gains"] in DESIGN_WEIGHTS and DESIGN_WEIGHTS[c["gains"]][0] in c:
        Q, R = (np.diag(c[name]) for name in DESIGN_WEIGHTS[c["gains"]])
    design = gains.design(params, c["gains"], c["Ts"], Q, R)
    K = design["K"]
    try:
        Ki = gains.integral_gain(K, *gains.operating_linearisation(params)) if c["integral"] else None
    except ValueError as err:
        raise ValueError(f"parameter 'gains' = {c['gains']!r} with integral action: {err} (the published K_i "
                         "belongs to the published K)") from err
    record = {k: v for k, v in design.items() if k != "K"}
    record.update(K=K.tolist(), Ki=None if Ki is None else Ki.tolist(), command=c["command"])
    return LqrPid(K, Ki, c["current_limit"], gains.INTEGRATED_STATES), record


def check_weight_change(running: dict, proposed: dict) -> None:
    """Live weights: only those of the design in use mean anything."""
    changed = {name for names in DESIGN_WEIGHTS.values() for name in names if proposed[name] != running[name]}
    used = set(DESIGN_WEIGHTS.get(proposed["gains"], ()))
    if changed - used:
        raise ValueError(f"{', '.join(sorted(changed - used))} do not apply to gains={proposed['gains']!r} "
                         f"(live weights of this run: {', '.join(sorted(used)) or 'none, K is the published one'})")


def feedforward(cfg: dict):
    params, kind = Flex2Params.from_config(cfg), cfg["feedforward"]
    return lambda x_ref: feedforward_current(params, kind, x_ref)


CONTROL = ControlDesign(
    reference_parameters=REFERENCE_PARAMETERS,
    feedback_parameters=LQR_PID_PARAMETERS,
    feedforward_parameters=FEEDFORWARD_PARAMETERS,
    names=lambda cfg: (JOINT_NAMES, MOTOR_NAMES),
    reference=lambda cfg, t: reference(cfg["reference"], t, cfg["set_point"]),
    feedback=law_from_config,
    feedforward=feedforward,
    check_feedback_change=check_weight_change,
)
