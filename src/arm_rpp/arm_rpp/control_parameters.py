"""Parameter schemas of the rpp nodes (single source for defaults, bounds, docs and the launcher)."""
from arm_common.parameters import Param, control_period
from arm_rpp.pid_forms import ANTI_WINDUP
from arm_rpp.controller import CONTROLLERS
from arm_rpp.lqr import GAIN_SETS
from arm_rpp.parameters import RPP_MODEL_PARAMETERS

RPP_REFERENCE_PARAMETERS = (
    Param("step", "float", 10.0, "reference position of every joint from t = 0 (the source's step of 10)",
          "rad, m, m", min=1e-3, max=1e4),
    control_period("control period: the reference of the next step is sent one step ahead"),
)

RPP_CONTROLLER_PARAMETERS = RPP_MODEL_PARAMETERS + (
    Param("controller", "str", "pid_parallel", "eq 9 or eq 10 as printed, the textbook PID forms, or the LQR",
          choices=CONTROLLERS),
    Param("lqr_gains", "str", "published", "LQR k: the published one, or control.lqr's with the weights that "
          "reproduce it or with the printed weights", choices=GAIN_SETS),
    Param("derivative_filter_n", "float", 1000.0, "PID derivative filter Tf = Td/N (inf: none); 1000 keeps the "
          "ideal PID's step responses within 1 %", min=1e-3, allow_inf=True),
    Param("effort_limit", "float", float("inf"), "largest magnitude of the torque (joint 1) or force (joints "
          "2, 3) commanded; the PID's anti-windup acts at it", "N·m, N", min=1e-6, allow_inf=True),
    Param("anti_windup", "str", "conditional", "PID anti-windup at the effort limit", choices=ANTI_WINDUP),
    control_period(),
)
