# rpp, section 4 of the paper (docs/sources.md): a step of 10 on every joint at t = 0, each joint under its own controller.
# duration 15 s: every response the model settles in finite time is in (the slowest, LQR joint 2, at 9.4 s);
# LQR joint 1 (slowest closed-loop pole -3.5e-5 1/s, tau = 28 600 s) would need ~1e5 s: docs/rpp.md.
name: rpp-step
system: rpp
description: "rpp step of 10 on each joint: PID (eq 9 / eq 10) or LQR, zoh, Ts = 1 ms, 15 s"
settings:
  controller: pid_parallel   # pid_parallel | pid_interactive | pid_textbook_parallel | pid_textbook_series | lqr
  model: design              # design (each controller's own) | transfer_function | printed_state_space
  lqr_gains: published       # published | reproducing_weights | printed_weights
  step: 10.0
  derivative_filter_n: 1000.0
  effort_limit: .inf
  anti_windup: conditional   # conditional | back_calculation | none
  k_t: [1.0, 1.0, 1.0]
  Ts: 0.001
  duration: 15.0
  compose: false           # true: all nodes in one process (same topics, recording, numbers)
window: [0.0, .inf]
