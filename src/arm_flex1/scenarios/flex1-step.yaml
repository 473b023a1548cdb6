# flex1: the single flexible-joint arm, hanging at rest, steps to hold its link at 1 rad from the vertical.
# LQR on the linearisation about the set point, gravity feedforward i* = M g L sin(q1*) / k_t, zoh, Ts = 1 ms.
name: flex1-step
system: flex1
description: "flex1 step from hanging (0) to q1* = 1 rad: LQR + gravity feedforward, zoh, Ts = 1 ms, 3 s"
settings:
  setpoint: 1.0              # rad, from hanging straight down
  Q: [100.0, 1.0, 1.0, 0.01] # LQR weights on (q1, q1_dot, q2, q2_dot)
  R: 1.0                     # LQR weight on the current
  current_limit: .inf        # A (the driver's; .inf: none)
  Ts: 0.001
  duration: 3.0
  compose: false             # true: all nodes in one process (same topics, recording, numbers)
window: [0.0, .inf]
