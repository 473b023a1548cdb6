sim:
  ros__parameters:
    J: 0.0002
    L1: 0.8
    L2: 0.8
    Ts: 0.001
    answer_timeout_s: 10.0
    b_s: 510.0
    b_v: 0.02
    clock: lockstep
    command: policy
    display_hz: 30.0
    divergence_limit: 10000.0
    duration: 20.0
    g: 9.8
    k_a: 6.0
    k_s: 450.0
    k_t: 0.8
    m1: 1.0
    m2: 1.0
    progress_every_s: 5.0
    realtime_cpu: -1
    realtime_gc: frozen
    realtime_priority: 0
    realtime_thread: true
    retransmit_s: 0.5
    run_settings: '{"L2": 0.8, "Ts": 0.001, "command": "policy", "compose": false,
      "controller": "pd_ff", "current_limit": "inf", "duration": 20.0, "feedforward":
      "published", "gains": "published", "m2": 1.0, "reference": "point", "substeps":
      10, "variant": "published"}'
    scenario: flex2-point
    start_settle_s: 0.0
    start_timeout_s: 60.0
    substeps: 10
    system: flex2
    urdf: ''
    variant: published
    wait_for_nodes: reference,lqr_pid,feedforward,current_driver,recorder
    window:
    - 15.0
    - 20.0
