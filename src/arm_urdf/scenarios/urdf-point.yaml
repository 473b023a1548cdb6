# An arm from a URDF moves point to point in joint space: a quintic from q0 to the set point.
name: urdf-point
system: urdf
description: "any URDF arm moves point to point (quintic in joint space): LQR from the model + gravity feedforward"
settings:
  urdf: rrr
  controller: lqr
  reference: point
  q0: [0.0, 0.0, 0.0]
  set_point: [0.6, -0.4, 0.8]
  move_start: 0.2            # s
  move_time: 1.0             # s
  Ts: 0.001
  duration: 2.0
window: [0.0, .inf]
