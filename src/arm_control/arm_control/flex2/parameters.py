"""Parameter schemas of the arm_control nodes (single source for defaults, bounds, docs and the launcher)."""
from arm_common.parameters import Param
from arm_models.flex2.parameters import FLEX2_MODEL_PARAMETERS as MODEL_PARAMETERS

LQR_PID_PARAMETERS = MODEL_PARAMETERS + (
    Param("gains", "str", "published", "feedback gain: chapter 3's K, continuous LQR, or dlqr at Ts",
          choices=("published", "lqr", "dlqr")),
    Param("integral", "bool", False, "integral action on e1, e3, e5, e7 with the published K_i (pid_ff)"),
    Param("command", "str", "policy", "zoh: a current per step; policy: the law over the step",
          choices=("zoh", "policy")),
    Param("Ts", "float", 1e-3, "control period", "s", min=1e-7, max=0.1),
    Param("current_limit", "float", float("inf"), "drive current limit, for anti-windup", "A",
          min=0.0, allow_inf=True),
)

FEEDFORWARD_PARAMETERS = MODEL_PARAMETERS + (
    Param("feedforward", "str", "published", "eq 2.50 as printed, or the physical gravity current",
          choices=("published", "physical")),
)

REFERENCE_PARAMETERS = (
    Param("reference", "str", "point", "reference trajectory", choices=("point", "rotating")),
    Param("Ts", "float", 1e-3, "control period: the reference of the next step is sent one step ahead",
          "s", min=1e-7, max=0.1),
)
