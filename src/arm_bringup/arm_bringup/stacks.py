"""Which nodes a scenario starts and the parameters each gets: scenario settings → node parameters.

The schemas of the nodes (imported here, no ROS needed) validate every parameter before any process
starts, so a bad setting stops the launch with the parameter's name and allowed range and starts nothing.
"""
from __future__ import annotations

from dataclasses import dataclass

from arm_common.parameters import ParameterError, validate
from arm_control.parameters import FEEDFORWARD_PARAMETERS, LQR_PID_PARAMETERS, REFERENCE_PARAMETERS
from arm_motor_drive.parameters import DRIVER_PARAMETERS
from arm_sim.parameters import SIM_PARAMETERS

CONTROLLERS = ("pd", "pd_ff", "pid_ff")
FLEX2_SCHEMAS = (REFERENCE_PARAMETERS, LQR_PID_PARAMETERS, FEEDFORWARD_PARAMETERS, DRIVER_PARAMETERS,
                 SIM_PARAMETERS)


@dataclass(frozen=True)
class NodeSpec:
    package: str
    executable: str
    name: str
    params: dict
    schema: tuple = ()


def _pick(schema, settings: dict) -> dict:
    names = {p.name for p in schema}
    return {k: v for k, v in settings.items() if k in names}


DRIVE_PARAMETER_NAMES = ("mode", "R_a", "L_a", "k_b", "V_s", "pwm_hz", "bandwidth_hz")


def flex2_drive_settings(settings: dict) -> dict:
    """The drive parameters of flex2 settings: the given ones over the driver's defaults, and the back-EMF
    constant of the motor the plant models (k_b = k_t in SI) unless k_b is given."""
    out = {p.name: settings.get(p.name, p.default) for p in DRIVER_PARAMETERS if p.name in DRIVE_PARAMETER_NAMES}
    out["k_b"] = settings.get("k_b", settings.get("k_t", next(p.default for p in SIM_PARAMETERS if p.name == "k_t")))
    return out


def require_ideal_drive(system: str, settings: dict) -> None:
    """The electrical drive models flex2's DC motors; the other arms take their currents as ideal."""
    mode = settings.get("mode", "ideal")
    if mode != "ideal":
        raise ParameterError("mode", mode, f"'ideal' for {system} (the electrical drive is modelled for flex2)")


def flex2_nodes(settings: dict) -> list[NodeSpec]:
    s = dict(settings)
    controller = s.pop("controller")
    if controller not in CONTROLLERS:
        raise ParameterError("controller", controller, "one of " + ", ".join(map(repr, CONTROLLERS)))
    with_ff = controller in ("pd_ff", "pid_ff")
    s["integral"] = controller == "pid_ff"
    nodes = [
        NodeSpec("arm_control", "reference", "reference", _pick(REFERENCE_PARAMETERS, s), REFERENCE_PARAMETERS),
        NodeSpec("arm_control", "lqr_pid", "lqr_pid", _pick(LQR_PID_PARAMETERS, s), LQR_PID_PARAMETERS),
    ]
    if with_ff:
        nodes.append(NodeSpec("arm_control", "feedforward", "feedforward", _pick(FEEDFORWARD_PARAMETERS, s),
                              FEEDFORWARD_PARAMETERS))
    driver = _pick(DRIVER_PARAMETERS, s)
    driver["use_feedforward"] = with_ff
    if driver.get("mode", "ideal") != "ideal" and s.get("command", "policy") != "zoh":
        raise ParameterError("mode", driver["mode"], "'ideal' with command=policy (the electrical drive is a "
                             "sampled current loop: use command=zoh)")
    driver["k_b"] = flex2_drive_settings(s)["k_b"]
    nodes.append(NodeSpec("arm_motor_drive", "current_driver", "current_driver", driver, DRIVER_PARAMETERS))
    sim = _pick(SIM_PARAMETERS, s)
    sim["system"] = "flex2"
    sim["wait_for_nodes"] = ",".join([n.name for n in nodes] + ["recorder"])
    nodes.append(NodeSpec("arm_sim", "sim", "sim", sim, SIM_PARAMETERS))
    known = {p.name for schema in FLEX2_SCHEMAS for p in schema} | {"controller"}
    unused = sorted(set(settings) - known)
    if unused:
        raise ParameterError(unused[0], settings[unused[0]],
                             "a setting of the flex2 stack: " + ", ".join(sorted(known)))
    return nodes


# Settings that choose how a run is launched rather than what a node does.
LAUNCH_SETTINGS = ("compose",)


def resolve(system: str, settings: dict) -> list[NodeSpec]:
    """The nodes of a run with validated parameters (ParameterError names the first bad one)."""
    from arm_bringup.systems import stack_function
    nodes = stack_function(system)({k: v for k, v in settings.items() if k not in LAUNCH_SETTINGS})
    return [NodeSpec(n.package, n.executable, n.name, validate(n.schema, n.params), n.schema) for n in nodes]
