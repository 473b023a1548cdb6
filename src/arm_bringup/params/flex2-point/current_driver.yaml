current_driver:
  ros__parameters:
    L_a: 0.002
    R_a: 1.0
    Ts: 0.001
    V_s: 300.0
    bandwidth_hz: 1000.0
    command: policy
    current_limit: .inf
    diagnostics_every: 1000
    joints: link1,link2,motor1,motor2
    k_b: 0.8
    mode: ideal
    motor_L_a: []
    motor_R_a: []
    motor_current_limit: []
    motor_joints: ''
    motor_k_b: []
    motors: motor1,motor2
    on_reject: hold
    pwm_hz: 20000.0
    reductions: []
    reject_above: 1000000000.0
    slew_rate: .inf
    use_feedforward: true
    watchdog_command: zero
    watchdog_s: 5.0
