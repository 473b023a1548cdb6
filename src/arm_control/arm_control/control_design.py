"""What arm_control's generic nodes (`reference`, `lqr_pid`, `feedforward`) need of an arm.

An arm that runs on these nodes gives a `ControlDesign` in its System's `control` field
(`arm_common.system`): each node declares the design's schema for it and calls its functions, so nothing in
arm_control names an arm. The node's `system` parameter chooses the arm (flex2 by default, so that
`ros2 run arm_control lqr_pid` runs flex2's as it always has).

Every function takes the node's validated parameters (`cfg`): an arm whose joints come from a file (a URDF)
reads them there. The nodes read two parameters themselves, so the schemas declare them: `Ts` (the reference's
and the feedback's control period [s]) and `command` (the feedback's: `zoh` or `policy`).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from arm_common import system
from arm_common.parameters import Param

DEFAULT_SYSTEM = "flex2"


def _no_live_rule(running: dict, proposed: dict) -> None:
    """Every live change the schema allows can run."""


@dataclass(frozen=True)
class ControlDesign:
    """An arm's parts of the reference, feedback and feedforward nodes.

    names(cfg) -> (joint names, motor names): the /joint_states entries in state order, and the motors.
    reference(cfg, t) -> (x̃, dx̃/dt): the reference state at simulated time t [s].
    feedback(cfg) -> (law, record): an `arm_control.lqr_pid.LqrPid`-like law (current, law, integrate, K)
        and its design record (JSON-able: gains and weights, for /arm/controller_design).
    feedforward(cfg) -> (x̃ -> currents per motor).
    check_feedback_change(running, proposed): ValueError when a live change cannot run.
    """
    reference_parameters: tuple[Param, ...]
    feedback_parameters: tuple[Param, ...]
    feedforward_parameters: tuple[Param, ...]
    names: Callable[[dict], tuple[tuple, tuple]]
    reference: Callable[[dict, float], tuple]
    feedback: Callable[[dict], tuple]
    feedforward: Callable[[dict], Callable]
    check_feedback_change: Callable[[dict, dict], None] = _no_live_rule


def system_parameter() -> Param:
    return Param("system", "str", DEFAULT_SYSTEM, "the arm whose control design the node runs: a registered "
                 "system with a control design", choices=system.names())


def design_of(system_name: str) -> ControlDesign:
    """The arm's ControlDesign (UnknownSystem for an unknown arm, LookupError for one without a design)."""
    chosen = system.get(system_name)
    if not chosen.control:
        raise LookupError(f"system {system_name!r} has no control design for arm_control's nodes")
    return chosen.load("control")


def node_schema(system_name: str, node: str) -> tuple[Param, ...]:
    """The full schema of one generic node (`reference`, `feedback` or `feedforward`) for an arm."""
    return (system_parameter(),) + getattr(design_of(system_name), f"{node}_parameters")


def chosen_system(parameter_overrides: dict) -> str:
    """The `system` a node was started with (its parameter file or `-p system:=...`), before it declares any."""
    chosen = parameter_overrides.get("system")
    return DEFAULT_SYSTEM if chosen is None else chosen.value
