lqr_pid:
  ros__parameters:
    J: 0.0002
    L1: 0.8
    L2: 0.8
    Ts: 0.001
    b_s: 510.0
    b_v: 0.02
    command: policy
    current_limit: .inf
    dlqr_Q:
    - 10000.0
    - 1.0
    - 10000.0
    - 1.0
    - 100.0
    - 0.01
    - 100.0
    - 0.01
    dlqr_R:
    - 1.0
    - 1.0
    g: 9.8
    gains: published
    integral: false
    k_a: 6.0
    k_s: 450.0
    k_t: 0.8
    lqr_Q:
    - 1000000000.0
    - 100.0
    - 1000000000.0
    - 100.0
    - 1000000000.0
    - 100.0
    - 1000000000.0
    - 100.0
    lqr_R:
    - 0.001
    - 0.001
    m1: 1.0
    m2: 1.0
    system: flex2
    variant: published
