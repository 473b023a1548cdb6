"""The current driver's parameter schema."""
from arm_common.parameters import Param, control_period

DRIVER_PARAMETERS = (
    Param("joints", "str", "link1,link2,motor1,motor2", "joints of the state, in order (the law's columns)"),
    Param("motors", "str", "motor1,motor2", "motors the driver feeds, in order"),
    Param("command", "str", "policy", "zoh: send a current per step; policy: send the law over the step",
          choices=("zoh", "policy")),
    Param("use_feedforward", "bool", True, "wait for /arm/current/feedforward as well as the feedback"),
    control_period("control period (for the slew limit)"),
    Param("current_limit", "float", float("inf"), "largest |current| delivered to a motor", "A",
          min=0.0, allow_inf=True, live=True),
    Param("slew_rate", "float", float("inf"), "largest current change per second (zoh)", "A/s",
          min=0.0, allow_inf=True, live=True),
    Param("reject_above", "float", 1e9, "a command larger than this is corrupt: rejected", "A",
          min=0.0, allow_inf=True, live=True),
    Param("on_reject", "str", "hold", "what a rejected step gets: the last good command, or zero",
          choices=("hold", "zero")),
    Param("watchdog_s", "float", 5.0, "an input silent this long after the state of its step (armed after "
          "the first step): the driver sends the safe command for that step, flagged, and names the silent node",
          "s", min=0.001, max=3600.0, live=True),
    Param("watchdog_command", "str", "zero", "the safe command: zero current, or hold the last held current "
          "(without feedback)", choices=("zero", "hold")),
    Param("mode", "str", "ideal", "ideal: the commanded current reaches the motor (the source's assumption); "
          "electrical: PI current loop, averaged four-quadrant chopper and armature; switching: the chopper's "
          "PWM states themselves (electrical and switching need command=zoh)",
          choices=("ideal", "electrical", "switching")),
    Param("R_a", "float", 1.0, "armature resistance", "Ω", min=1e-4, max=1e3),
    Param("L_a", "float", 0.002, "armature inductance", "H", min=1e-7, max=10.0),
    Param("k_b", "float", 0.8, "back-EMF constant (= k_t in SI; the flex2 stack passes the plant's k_t)",
          "V·s/rad", min=0.0, max=1e3),
    Param("V_s", "float", 300.0, "supply voltage of the bridge: |V| ≤ V_s", "V", min=0.1, max=1e12),
    Param("pwm_hz", "float", 20_000.0, "PWM frequency, also the current loop's sampling rate (a whole number "
          "of PWM periods per Ts)", "Hz", min=10.0, max=1e9),
    Param("bandwidth_hz", "float", 1_000.0, "current-loop bandwidth (at most pwm_hz/4)", "Hz",
          min=0.1, max=2.5e8),
    Param("motor_R_a", "float_array", [], "armature resistance per motor, in `motors` order ([]: R_a for every "
          "motor)", "Ω", min=1e-9, max=1e4),
    Param("motor_L_a", "float_array", [], "armature inductance per motor ([]: L_a for every motor)", "H",
          min=1e-9, max=10.0),
    Param("motor_k_b", "float_array", [], "back-EMF constant per motor, motor side ([]: k_b for every motor)",
          "V·s/rad", min=0.0, max=1e3),
    Param("motor_current_limit", "float_array", [], "largest |current| per motor, besides current_limit ([]: "
          "current_limit alone)", "A", min=0.0, allow_inf=True),
    Param("motor_joints", "str", "", "the state joint whose velocity turns each motor, in `motors` order (a rotor, "
          "or the link of a rigid transmission; '': the motors' own names)"),
    Param("reductions", "float_array", [], "each motor's reduction N: its shaft speed is N times its joint's "
          "velocity ([]: 1 for every motor)", min=1e-12, max=1e12),
    Param("diagnostics_every", "int", 1000, "publish /diagnostics every this many steps", min=1,
          max=10_000_000),
)


DRIVE_PARAMETER_NAMES = ("mode", "R_a", "L_a", "k_b", "V_s", "pwm_hz", "bandwidth_hz")


def drive_settings(settings: dict, motor_k_t: float) -> dict:
    """The electrical drive's parameters of a run's settings: the given ones over the driver's defaults, and
    the back-EMF constant of the motor the plant models (k_b = k_t in SI) unless k_b is given."""
    out = {p.name: settings.get(p.name, p.default) for p in DRIVER_PARAMETERS if p.name in DRIVE_PARAMETER_NAMES}
    out["k_b"] = settings.get("k_b", motor_k_t)
    return out


def require_ideal_drive(system: str, settings: dict) -> None:
    """A system whose motors have no electrical model takes its currents as ideal."""
    from arm_common.parameters import ParameterError
    mode = settings.get("mode", "ideal")
    if mode != "ideal":
        raise ParameterError("mode", mode, f"'ideal' for {system} (the electrical drive is modelled for flex2 and "
                             "arms from a URDF)")
