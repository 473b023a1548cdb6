"""The RRR arm's parameters (Table 2 of the source) and its motors: declared once for every node that holds a
model of the arm (sim, planner, controller)."""
from __future__ import annotations

from arm_common.parameters import Param
from arm_rrr.model import DEFAULT_PARAMS, RrrParams, RrrPlant

JOINT_NAMES = RrrPlant.joint_names
MOTOR_NAMES = ("motor1", "motor2", "motor3")

# Table 2 of the rrr source, declared once for every node that holds a model of the arm (sim, planner, controller).
RRR_MODEL_PARAMETERS = (
    Param("lengths", "float_array", list(DEFAULT_PARAMS.lengths), "link lengths l_i", "m", min=1e-3, max=100.0,
          length=3),
    Param("masses", "float_array", list(DEFAULT_PARAMS.masses), "link masses m_i", "kg", min=1e-6, max=1e4,
          length=3),
    Param("thickness", "float", DEFAULT_PARAMS.thickness, "bar thickness b (I_i = m_i (l_i² + b²)/12)", "m",
          min=0.0, max=10.0),
    Param("g", "float", DEFAULT_PARAMS.g, "gravity along −y", "m/s²", min=0.0, max=100.0),
)
# The drive: one motor per joint. The source has no drives; 1 N·m/A makes the current read as the torque.
RRR_MOTOR_PARAMETERS = (
    Param("k_t", "float", 1.0, "motor torque constant (τ = k_t·i)", "N·m/A", min=1e-6, max=1e3),
)

def model_from_config(config: dict, mass_matrix: str = "textbook") -> RrrParams:
    """The arm's parameters from a validated node configuration (RRR_MODEL_PARAMETERS)."""
    return RrrParams(lengths=tuple(config["lengths"]), thickness=config["thickness"],
                     masses=tuple(config["masses"]), g=config["g"], mass_matrix=mass_matrix)
