# flex2, section 3.1 of the dissertation (docs/sources.md): both links to fixed points (x̃1 = x̃5 = π/3, x̃3 = x̃7 = π/2), 20 s.
name: flex2-point
system: flex2
description: "flex2 point-to-point positioning (Table 3), published model, policy mode, Ts = 1 ms"
settings:
  reference: point
  controller: pd_ff        # pd | pd_ff | pid_ff
  variant: published       # published | physical
  command: policy          # policy | zoh
  gains: published         # published | lqr | dlqr
  feedforward: published   # published (eq 2.50) | physical (G/k_t)
  Ts: 0.001
  duration: 20.0
  substeps: 10
  m2: 1.0
  L2: 0.8
  current_limit: .inf
  compose: false           # true: all nodes in one process (same topics, recording, numbers)
window: [15.0, 20.0]
