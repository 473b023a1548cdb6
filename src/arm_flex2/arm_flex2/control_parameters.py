"""Parameter schemas of flex2's control nodes (single source for defaults, bounds, docs and the launcher)."""
from arm_common.parameters import Param, control_period
from arm_flex2.parameters import FLEX2_MODEL_PARAMETERS as MODEL_PARAMETERS

LQR_PID_PARAMETERS = MODEL_PARAMETERS + (
    Param("gains", "str", "published", "feedback gain: chapter 3's K, continuous LQR, or dlqr at Ts",
          choices=("published", "lqr", "dlqr")),
    Param("integral", "bool", False, "integral action on e1, e3, e5, e7 with the published K_i (pid_ff)"),
    Param("command", "str", "policy", "zoh: a current per step; policy: the law over the step",
          choices=("zoh", "policy")),
    control_period(),
    Param("current_limit", "float", float("inf"), "drive current limit, for anti-windup", "A",
          min=0.0, allow_inf=True),
    # The LQR weights (diagonals) of each design; live: a change re-designs K at the next step.
    Param("lqr_Q", "float_array", [1e9, 1e2, 1e9, 1e2, 1e9, 1e2, 1e9, 1e2], "state weights of gains=lqr "
          "(diag Q, e1…e8)", min=0.0, length=8, live=True),
    Param("lqr_R", "float_array", [1e-3, 1e-3], "input weights of gains=lqr (diag R, motor 1, 2)",
          min=1e-12, length=2, live=True),
    Param("dlqr_Q", "float_array", [1e4, 1.0, 1e4, 1.0, 1e2, 1e-2, 1e2, 1e-2], "state weights of "
          "gains=dlqr (diag Q, e1…e8)", min=0.0, length=8, live=True),
    Param("dlqr_R", "float_array", [1.0, 1.0], "input weights of gains=dlqr (diag R, motor 1, 2)",
          min=1e-12, length=2, live=True),
)

FEEDFORWARD_PARAMETERS = MODEL_PARAMETERS + (
    Param("feedforward", "str", "published", "eq 2.50 as printed, or the physical gravity current",
          choices=("published", "physical")),
)

REFERENCE_PARAMETERS = (
    Param("reference", "str", "point", "reference trajectory", choices=("point", "rotating")),
    Param("set_point", "float_array", [1.0471975511965976, 1.5707963267948966], "the link angles the "
          "reference holds (point: θ̃1, θ̃2; rotating: θ̃1, link 2 spins); the motors' follow them. Live: a "
          "change takes effect at the next step", "rad", min=-10.0, max=10.0, length=2, live=True),
    control_period("control period: the reference of the next step is sent one step ahead"),
)
