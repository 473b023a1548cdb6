"""Parameter schemas of the rrr nodes (`rrr_reference`, `rrr_controller`): one source for defaults, bounds, docs."""
import math

from arm_common.parameters import Param, control_period
from arm_rrr.planning.redundancy_resolution import LOCAL_METHODS, SQUARE_METHODS
from arm_rrr.planning.square_task import DT, PATH_DURATION
from arm_rrr.planning.table4_cases import CASE5_LATER_ALPHAS_DEG
from arm_rrr.model import MASS_MATRIX_VARIANTS
from arm_rrr.parameters import RRR_MODEL_PARAMETERS, RRR_MOTOR_PARAMETERS

METHODS = LOCAL_METHODS + SQUARE_METHODS

RRR_REFERENCE_PARAMETERS = RRR_MODEL_PARAMETERS + (
    Param("method", "str", "local_weighted", "redundancy resolution: cases 1, 2 (local), 3, 4 (global), 5",
          choices=METHODS),
    Param("mass_matrix", "str", "textbook", "the planner's inertia: textbook, or appendix F's M11 (Table 4)",
          choices=MASS_MATRIX_VARIANTS),
    Param("k", "float", 0.0, "gravity weight in the null-space term (local methods)", min=0.0, max=1.0),
    Param("alpha_1a", "float", 0.0, "end-effector orientation at the start, vertex 1", "rad",
          min=-math.pi, max=math.pi),
    Param("later_alphas", "float_array", [math.radians(a) for a in CASE5_LATER_ALPHAS_DEG],
          "orientations at vertices 2, 3, 4 and 1 (end) (square methods; default case 5's)", "rad",
          min=-math.pi, max=math.pi, length=4),
    # The planner stores every step of the 2 s path: below 10 µs that is millions of samples a run.
    control_period("planning step = control period (the source integrates at 1 ms)", DT, max=0.01, min=1e-5),
    Param("duration", "float", PATH_DURATION, "planned time: the square takes 2 s", "s",
          min=1e-3, max=PATH_DURATION),
)

# The controller's model is the rigid arm (textbook inertia), whatever the planner used.
RRR_CONTROLLER_PARAMETERS = RRR_MODEL_PARAMETERS + RRR_MOTOR_PARAMETERS + (
    Param("omega_n", "float", 30.0, "natural frequency of the joint error dynamics (K_p = ω², K_d = 2ζω)",
          "rad/s", min=1e-3, max=1e4),
    Param("zeta", "float", 1.0, "damping ratio of the joint error dynamics", min=0.0, max=100.0),
)
