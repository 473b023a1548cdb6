"""Parameter schemas of the arm_control nodes (single source for defaults, bounds, docs and the launcher)."""
from arm_common.parameters import Param

MODEL_PARAMETERS = (
    Param("variant", "str", "published", "the flex2 model variant the controller is designed on",
          choices=("published", "physical")),
    Param("m1", "float", 1.0, "mass at the end of link 1", "kg", min=1e-6, max=1e3),
    Param("m2", "float", 1.0, "mass at the end of link 2", "kg", min=1e-6, max=1e3),
    Param("L1", "float", 0.8, "length of link 1", "m", min=1e-4, max=10.0),
    Param("L2", "float", 0.8, "length of link 2", "m", min=1e-4, max=10.0),
    Param("k_s", "float", 450.0, "joint stiffness", "N·m/rad", min=0.0, max=1e8),
    Param("b_s", "float", 510.0, "joint damping", "N·m·s/rad", min=0.0, max=1e8),
    Param("k_a", "float", 6.0, "link viscous friction", "N·m·s/rad", min=0.0, max=1e6),
    Param("b_v", "float", 0.02, "motor viscous friction", "N·m·s/rad", min=0.0, max=1e6),
    Param("J", "float", 0.0002, "motor inertia", "kg·m²", min=1e-9, max=1e3),
    Param("k_t", "float", 0.8, "motor torque constant", "N·m/A", min=1e-6, max=1e3),
    Param("g", "float", 9.8, "gravity", "m/s²", min=0.0, max=100.0),
)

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
)
