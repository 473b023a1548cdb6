current_driver:
  ros__parameters:
    Ts: 0.001
    command: policy
    current_limit: .inf
    diagnostics_every: 1000
    joints: link1,link2,motor1,motor2
    motors: motor1,motor2
    on_reject: hold
    reject_above: 1000000000.0
    slew_rate: .inf
    use_feedforward: true
    watchdog_command: zero
    watchdog_s: 5.0
