"""The parameters of arm_control's generic nodes (reference, lqr_pid, feedforward) for an arm from a URDF."""
from arm_common.parameters import Param, control_period
from arm_urdf.parameters import URDF_MODEL_PARAMETERS

REFERENCES = ("hold", "point", "trajectory")
CONTROLLERS = ("lqr", "pd_gravity", "computed_torque")

POSE_PARAMETERS = (
    Param("q0", "float_array", [], "the links' start, at rest ([]: all zero)", "rad, m", min=-1e4, max=1e4),
    Param("set_point", "float_array", [], "the links' set point: held (hold), reached (point), the design pose "
          "of every law ([]: q0; with a trajectory: its last row)", "rad, m", min=-1e4, max=1e4, live=True),
)

URDF_REFERENCE_PARAMETERS = URDF_MODEL_PARAMETERS + POSE_PARAMETERS + (
    Param("reference", "str", "hold", "hold: the set point from t = 0; point: a quintic from q0 to the set point; "
          "trajectory: the rows of a file", choices=REFERENCES),
    Param("move_start", "float", 0.5, "point: when the move starts", "s", min=0.0, max=1e5),
    Param("move_time", "float", 1.0, "point: how long the move takes", "s", min=1e-3, max=1e5),
    Param("trajectory", "str", "", "trajectory: a CSV or YAML file, one row per time (t, then the links' "
          "positions; docs/urdf.md)"),
    control_period("control period: the reference of the next step is sent one step ahead"),
)

URDF_FEEDBACK_PARAMETERS = URDF_MODEL_PARAMETERS + POSE_PARAMETERS + (
    Param("controller", "str", "lqr", "lqr: LQR about the set point on the model's linearisation; pd_gravity: PD "
          "with gravity compensation; computed_torque: the rigid model inverted", choices=CONTROLLERS),
    Param("integral", "bool", False, "lqr: integral action on the driven links' positions"),
    Param("lqr_design", "str", "discrete", "lqr: continuous, or discrete on the zero-order-hold model at Ts",
          choices=("continuous", "discrete")),
    Param("position_fraction", "float", 0.01, "the design rule's position error worth the peak current, as a "
          "fraction of each joint's range (Bryson's rule; the bandwidth rule of pd_gravity and computed_torque)",
          min=1e-6, max=1.0),
    Param("integral_time", "float", 1.0, "lqr with integral: the time over which an error's integral is weighted "
          "as the error itself", "s", min=1e-3, max=1e4),
    Param("bandwidth", "float_array", [], "pd_gravity, computed_torque: each motor's loop bandwidth ([]: the "
          "rule's)", "rad/s", min=1e-3, max=1e6),
    Param("command", "str", "zoh", "zoh: a current per step (the only mode of an arm from a URDF)", choices=("zoh",)),
    control_period(),
    Param("current_limit", "float", float("inf"), "drive current limit, for anti-windup", "A", min=0.0,
          allow_inf=True),
    Param("trajectory", "str", "", "with a trajectory: its file (the design pose is its last row)"),
)

URDF_FEEDFORWARD_PARAMETERS = URDF_MODEL_PARAMETERS
