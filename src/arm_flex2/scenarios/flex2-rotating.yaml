# flex2, sections 3.2-3.5 of the dissertation (docs/sources.md): link 1 fixed, link 2 spinning (x̃3 = x̃7 = sin t + t), 20 s.
name: flex2-rotating
system: flex2
description: "flex2 non-ideal excitation: link 2 rotating (Tables 4-7), set m2 and L2"
settings:
  reference: rotating
  controller: pd_ff
  variant: published
  command: policy
  gains: published
  feedforward: published
  Ts: 0.001
  duration: 20.0
  substeps: 10
  m2: 1.0
  L2: 0.05
  current_limit: .inf
  compose: false           # true: all nodes in one process (same topics, recording, numbers)
window: [15.0, 20.0]
