feedforward:
  ros__parameters:
    J: 0.0002
    L1: 0.8
    L2: 0.8
    b_s: 510.0
    b_v: 0.02
    feedforward: published
    g: 9.8
    k_a: 6.0
    k_s: 450.0
    k_t: 0.8
    m1: 1.0
    m2: 1.0
    system: flex2
    variant: published
