"""What the current driver needs of an arm's motors, from its URDF: each motor's armature and limit, and the
joint of the state whose velocity turns it.

Per actuator, in the model's motor order (`arm_urdf.model`), from its `<arm:motor>` (motor side, SI):

- `motor_R_a` = resistance [Ω], `motor_L_a` = inductance [H], `motor_k_b` = torque_constant: in SI the back-EMF
  constant equals the torque constant, k_b [V·s/rad] = k_t [N·m/A];
- `motor_current_limit` = current_limit [A] (inf: none);
- `motor_joints`: an elastic actuator's rotor (published under the actuator's name, its angle on the link side),
  a rigid one's link; `reductions`: N, so that the driver's shaft speed is ω = N v of that joint.
"""
from __future__ import annotations

from arm_urdf.model import UrdfArm


def motor_joints(arm: UrdfArm) -> tuple[str, ...]:
    """Per motor, the published joint that turns with it: its rotor when elastic, else the link it drives."""
    return tuple(arm.joint_names[rotor if rotor is not None else link]
                 for link, rotor in zip(arm.motor_joint, arm.motor_rotor))


def driver_parameters(arm: UrdfArm) -> dict:
    """The current driver's per-motor parameters of the arm (module docstring)."""
    links = arm.joint_names[:arm.link_count]
    actuators = [arm.description.actuator_of(links[j]) for j in arm.motor_joint]
    motors = [a.motor for a in actuators]
    return {"motor_joints": ",".join(motor_joints(arm)),
            "reductions": [a.reduction for a in actuators],
            "motor_R_a": [m.resistance for m in motors],
            "motor_L_a": [m.inductance for m in motors],
            "motor_k_b": [m.torque_constant for m in motors],
            "motor_current_limit": [m.current_limit for m in motors]}
