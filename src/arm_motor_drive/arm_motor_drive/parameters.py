"""The current driver's parameter schema."""
from arm_common.parameters import Param

DRIVER_PARAMETERS = (
    Param("joints", "str", "link1,link2,motor1,motor2", "joints of the state, in order (the law's columns)"),
    Param("motors", "str", "motor1,motor2", "motors the driver feeds, in order"),
    Param("command", "str", "policy", "zoh: send a current per step; policy: send the law over the step",
          choices=("zoh", "policy")),
    Param("use_feedforward", "bool", True, "wait for /arm/current/feedforward as well as the feedback"),
    Param("Ts", "float", 1e-3, "control period (for the slew limit)", "s", min=1e-7, max=0.1),
    Param("current_limit", "float", float("inf"), "largest |current| delivered to a motor", "A",
          min=0.0, allow_inf=True),
    Param("slew_rate", "float", float("inf"), "largest current change per second (zoh)", "A/s",
          min=0.0, allow_inf=True),
    Param("reject_above", "float", 1e9, "a command larger than this is corrupt: rejected", "A",
          min=0.0, allow_inf=True),
    Param("on_reject", "str", "hold", "what a rejected step gets: the last good command, or zero",
          choices=("hold", "zero")),
    Param("watchdog_s", "float", 5.0, "an input silent this long after the state of its step (armed after "
          "the first step): the driver sends the safe command for that step, flagged, and names the silent node",
          "s", min=0.001, max=3600.0),
    Param("watchdog_command", "str", "zero", "the safe command: zero current, or hold the last held current "
          "(without feedback)", choices=("zero", "hold")),
    Param("diagnostics_every", "int", 1000, "publish /diagnostics every this many steps", min=1,
          max=10_000_000),
)
