reference:
  ros__parameters:
    Ts: 0.001
    reference: point
