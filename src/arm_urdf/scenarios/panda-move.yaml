# The Franka Panda of the example-robot-data wheel (./arm install panda) carries a 2 kg payload in its hand
# from its ready pose to another, a quintic in joint space, under the LQR designed from its model, at 1 kHz
# in lockstep. --set urdf=panda-elastic: the same arm with series-elastic joints (docs/urdf.md).
name: panda-move
system: urdf
description: "Panda (7 DOF) moves a 2 kg payload, rigid or series-elastic joints: LQR from the model, 1 kHz"
settings:
  urdf: panda                # panda-elastic: a spring between each rotor and its link
  controller: lqr
  reference: point
  q0: [0.0, -0.785398163, 0.0, -2.35619449, 0.0, 1.57079632679, 0.785398163]   # the ready pose [rad]
  set_point: [0.5, -0.3, 0.2, -2.0, 0.1, 1.8, 0.6]
  payload_mass: 2.0          # kg, in the hand
  move_start: 0.2            # s
  move_time: 1.0             # s
  Ts: 0.001
  duration: 2.0
  layout: composed
window: [0.0, .inf]
