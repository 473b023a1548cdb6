# An arm from a URDF holds its pose against gravity: it starts at rest there, springs relaxed, and the LQR
# designed from the model (with the gravity feedforward) holds it. `--set urdf=PATH` for your own arm.
name: urdf-hold
system: urdf
description: "any URDF arm holds a pose against gravity: LQR from the model + gravity feedforward, zoh, 1 ms, 2 s"
settings:
  urdf: rrr                  # a URDF file, package://PACKAGE/PATH, or a built-in arm (flex1, flex2, rrr, panda...)
  controller: lqr            # lqr, pd_gravity, computed_torque
  q0: [0.4, 0.8, -0.5]       # rad: the start, and the pose held
  Ts: 0.001
  duration: 2.0
window: [0.0, .inf]
