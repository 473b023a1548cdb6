"""The parameters of an arm from a URDF, for every node that holds its model (sim, reference, controller,
feedforward): the file and what the file cannot say (gravity, a payload, a default transmission)."""
from arm_common.parameters import Param

URDF_MODEL_PARAMETERS = (
    Param("urdf", "str", "", "the arm: a URDF file, package://PACKAGE/PATH, or a built-in arm (flex1, flex2, rrr, "
          "panda, panda-elastic)"),
    Param("default_reduction", "float", 0.0, "an ideal motor of this reduction behind every moving joint without "
          "a transmission (0: such joints stay passive)", min=0.0, max=1e6),
    Param("gravity", "float_array", [0.0, 0.0, -9.81], "gravity in the base frame", "m/s²", min=-100.0, max=100.0,
          length=3),
    Param("payload_mass", "float", 0.0, "a point mass carried by `payload_link` (0: none)", "kg", min=0.0, max=1e4),
    Param("payload_link", "str", "", "the link that carries the payload ('': the last link of the chain)"),
    Param("payload_xyz", "float_array", [0.0, 0.0, 0.0], "where the payload sits in its link's frame", "m",
          min=-100.0, max=100.0, length=3),
)

# The sim declares `urdf` among its common parameters (any system's sim may take a URDF plant).
URDF_SIM_PARAMETERS = tuple(p for p in URDF_MODEL_PARAMETERS if p.name != "urdf") + (
    Param("q0", "float_array", [], "initial link positions, at rest, springs relaxed ([]: all zero)", "rad, m",
          min=-1e4, max=1e4),
    Param("substeps", "int", 10, "integration sub-steps per control period", min=1, max=100_000),
    Param("integrator", "str", "auto", "rk4: fixed RK4 sub-steps; exponential: frozen-Jacobian exponential Euler "
          "(stiff springs and rotors); auto: exponential when the fastest linear mode is too fast for RK4 at "
          "the sub-step", choices=("auto", "rk4", "exponential")),
)
