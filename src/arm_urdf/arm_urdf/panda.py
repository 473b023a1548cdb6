"""The Franka Emika Panda of the ``example-robot-data`` wheel (an optional install: URDF and meshes inside the
wheel, nothing downloaded), with motors of our own choosing, rigid or series-elastic.

The fingers are locked closed (fixed at 0, their 15 g each merged into the hand): 7 DOF. The URDF carries no
transmission, so `ACTUATORS` gives each joint one, with numbers of a plausible drive (none is published by
Franka); the URDF's own joint damping (0.003 N·m·s/rad) stays.

- Reduction N = 100, a harmonic drive, as usual for arms of this class.
- Joints 1–4 (87 N·m in the URDF): a frameless brushless motor of k_t = 0.1 N·m/A and 10 A, so
  N k_t i_max = 100 N·m covers the 87 N·m; rotor plus wave generator J_m = 1e-5 kg·m², reflected
  N² J_m = 0.1 kg·m² (the armature commonly given to this arm's joints in simulators).
- Joints 5–7 (12 N·m): k_t = 0.03 N·m/A and 5 A (15 N·m), J_m = 5e-6 kg·m² (0.05 kg·m² reflected).
- Armatures: R_a = 0.5 Ω, L_a = 0.4 mH (joints 1–4), 1.5 Ω and 1 mH (5–7): electrical time constants of
  0.8 and 0.7 ms, as motors of those sizes have.
- Rotor viscous friction 1e-5 N·m·s/rad on the motor side: 0.1 N·m·s/rad at the joint.
- Series-elastic variant: the harmonic drive's flexspline as the spring, k = 2·10⁴ N·m/rad (joints 1–4) and
  10⁴ N·m/rad (5–7), the order of the torsional stiffness catalogued for harmonic drives of sizes 20–25 and
  14–17, and d = 5 and 2 N·m·s/rad across it (≈ 5 % of critical damping of each rotor against its spring,
  2 ζ √(k N² J_m)). The rotor against a held link then rings at √(k / N² J_m) ≈ 450 rad/s (71 Hz).
"""
from __future__ import annotations

from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

from arm_urdf.description import Description, parse
from arm_urdf.overlay import ActuatorSpec, add_transmissions

PANDA_URDF = "example-robot-data/robots/panda_description/urdf/panda.urdf"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
JOINTS = tuple(f"panda_joint{k}" for k in range(1, 8))
# Franka's own "ready" pose (0, −π/4, 0, −3π/4, 0, π/2, π/4) [rad], where panda-move starts.
READY_POSE = (0.0, -0.785398163, 0.0, -2.35619449, 0.0, 1.57079632679, 0.785398163)

_LARGE = dict(torque_constant=0.1, resistance=0.5, inductance=4e-4, rotor_inertia=1e-5, viscous_friction=1e-5,
              current_limit=10.0)
_SMALL = dict(torque_constant=0.03, resistance=1.5, inductance=1e-3, rotor_inertia=5e-6, viscous_friction=1e-5,
              current_limit=5.0)
ACTUATORS = {joint: ActuatorSpec(100.0, _LARGE if k < 4 else _SMALL) for k, joint in enumerate(JOINTS)}
ELASTIC = {joint: dict(stiffness=2e4, damping=5.0) if k < 4 else dict(stiffness=1e4, damping=2.0)
           for k, joint in enumerate(JOINTS)}


def share_folder() -> Path:
    """The wheel's ``share`` folder (it holds ``example-robot-data/``): the package root for its
    ``package://example-robot-data/…`` meshes. FileNotFoundError when the wheel is not installed."""
    try:
        folder = Path(distribution("example-robot-data").locate_file("cmeel.prefix/share"))
    except PackageNotFoundError:
        raise FileNotFoundError("the Panda needs the example-robot-data wheel: ./arm install panda") \
            from None
    if not (folder / PANDA_URDF).is_file():
        raise FileNotFoundError(f"example-robot-data has no {PANDA_URDF} under {folder}")
    return folder


def panda_text(elastic: bool = False) -> str:
    """The wheel's Panda URDF with our transmissions appended (series-elastic ones when `elastic`)."""
    share = share_folder()
    specs = {joint: ActuatorSpec(spec.reduction, spec.motor, ELASTIC[joint] if elastic else {})
             for joint, spec in ACTUATORS.items()}
    return add_transmissions((share / PANDA_URDF).read_text(encoding="utf-8"), specs)


def panda_description(elastic: bool = False, check_meshes: bool = True) -> Description:
    """The 7-DOF Panda (fingers locked), its meshes resolved inside the wheel."""
    share = share_folder()
    described = parse(panda_text(elastic), path=share / PANDA_URDF, package_roots=[share],
                      check_meshes=check_meshes)
    return described.locked(FINGERS)
